// Diagnostics of an orientation estimate on a BROAD trial that are not scores: how much of its
// error a sub-sample timing offset, the IMU's lag behind the optical reference, a constant
// misalignment of the reference, or the initial rest explains (bench/smoother/broad_smoother
// --diagnostics prints them). Each reads the estimate differently and scores it with
// ScoreBroadTrial (eval/broad_runner.h).
#ifndef MIMU_EVAL_BROAD_DIAGNOSTICS_H_
#define MIMU_EVAL_BROAD_DIAGNOSTICS_H_

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "calib/mag_sphere.h"
#include "calib/time_offset.h"
#include "core/io/broad_mat.h"
#include "core/types.h"
#include "eval/metrics.h"

namespace mimu::eval {

/// The estimate read `shift` samples off: sample k carries q_{k+shift}, the index clamped to
/// [0, n − 1]. Timestamps and the other columns stay.
Trajectory ShiftedBySamples(const Trajectory& tr, int shift);

/// The trajectory read `shift_s` (s) later: sample k carries the orientation at t_k + shift_s
/// (slerp, core/signal.h ResampleOrientation; NaN beyond the ends, which scoring skips).
Trajectory ReadLater(const Trajectory& tr, double shift_s);

/// The diagnostics of one estimate of one trial.
struct BroadDiagnostics {
  RmseSet early, late;  ///< the estimate read one sample early (q_{k-1}) / late (q_{k+1})
  /// Mean earth-frame error rotation 2·vec(q_est ⊗ q_ref*) over the reference samples before
  /// the movement phase, deg (east, north, up).
  Vec3 rest_error_deg = Vec3::Zero();
  int rest_samples = 0;
  calib::TimeOffsetEstimate lag;  ///< the IMU behind the reference, movement phase
  RmseSet lag_floor;              ///< the reference against itself delayed by the lag
  RmseSet at_lag;                 ///< the estimate read the lag later
  RmseSet at_lag_aligned;         ///< ...and with calib::FitConstantRotations' rotations removed
  Vec3 earth_deg = Vec3::Zero(), sensor_deg = Vec3::Zero();  ///< those rotations, deg

  nlohmann::json ToJson() const;
};

/// All of the above for `est` on `trial` (est on the IMU timestamps; throws mimu::Error like
/// ScoreBroadTrial otherwise). The lag figures are left empty when lag.estimated is false.
BroadDiagnostics DiagnoseBroadTrial(const io::BroadTrial& trial, const Trajectory& est);

/// The hard iron that best explains the magnetometer given the REFERENCE orientation
/// (calib::FitHardIronWithOrientation) over the samples where `exclude` is 0 and the reference
/// is finite, the magnetometer read `mag_delay_s` later (smoother::ShiftMagnetometer; the
/// smoother's latency estimate). A check of the premise that a hard iron explains a trial's
/// heading error, not a method: it needs the reference. `exclude` has the trial's size (e.g. a
/// smoother's mag_disturbed flags).
calib::OrientedHardIronFit FitHardIronToReference(const io::BroadTrial& trial, double mag_delay_s,
                                                  const VecX& exclude);

/// One trial's row of the diagnostics tables.
struct BroadDiagnosticsRow {
  std::string trial;
  RmseSet as_given;      ///< the estimate's own scores (the middle column of the timing table)
  double dip_deg = 0.0;  ///< the estimator's dip, deg, for the tilt-explained heading
  BroadDiagnostics diagnostics;
};

/// The three tables with a mean row each, as broad_smoother --diagnostics prints them:
/// timing (early / as given / late), IMU lag, initial rest, each with its caption.
std::string FormatBroadDiagnostics(const std::vector<BroadDiagnosticsRow>& rows);

}  // namespace mimu::eval

#endif  // MIMU_EVAL_BROAD_DIAGNOSTICS_H_
