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

/// Window of the slow/fast split of the aligned tilt error, s.
inline constexpr double kTiltSplitWindowS = 1.0;

/// RMS of the tilt error of `est` against `ref` (both on the same timestamps): the east and
/// north components of the earth-frame error rotation 2·vec(q_est ⊗ q_ref*), deg, over the
/// samples where `mask` is nonzero and both are finite; whole, its centred moving average over
/// `window_s` (over the valid samples within ±window_s/2), and the rest.
struct TiltScales {
  double all_deg = 0.0, slow_deg = 0.0, fast_deg = 0.0;
  int samples = 0;
};
TiltScales TiltByTimeScale(const Trajectory& est, const Trajectory& ref, const VecX& mask,
                           double window_s = kTiltSplitWindowS);

/// RMS angle, deg, between the reference's own rotation over m samples in the IMU's axes,
/// Exp(δ) ⊗ ref_k* ⊗ ref_{k+m} ⊗ Exp(−δ) (δ: the sensor-frame rotation of
/// calib::FitConstantRotations, ref ≈ Exp(ε) ⊗ q ⊗ Exp(δ)), and the gyro's, the product of
/// Exp((ω_j − b_j) Δt_j) over j = k+1..k+m (q_k after gyro sample k), over the k whose m + 1
/// samples are all in `mask` with a finite reference. `ref` is on the IMU's time base (read at
/// its lag); `bias` is the estimate's gyro bias per sample (empty: zero). A disagreement that
/// does not grow with m is the reference's jitter (√2 times its RMS per sample when white);
/// one that grows is a rate error: a gyro scale error, or timing.
double ReferenceGyroDisagreement(const ImuLog& imu, const Trajectory& ref, const VecX& mask,
                                 const MatX3& bias, const Vec3& sensor_rotvec, int m);
/// The increments of BroadDiagnostics::ref_gyro_deg, samples.
inline constexpr int kIncrementSamples[3] = {1, 10, 100};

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
  /// The aligned estimate's tilt error (east and north components of its earth-frame error
  /// rotation) over the movement phase, split by time scale: RMS of its centred moving average
  /// over kTiltSplitWindowS (slow) and of the rest (fast), and of the whole, deg. Over a second
  /// the gyro's integration is accurate to hundredths of a degree, so the fast part is either
  /// reference jitter or tilt the gyro did not see.
  double tilt_rms_deg = 0.0, tilt_slow_rms_deg = 0.0, tilt_fast_rms_deg = 0.0;
  /// ReferenceGyroDisagreement over kIncrementSamples[i] samples, deg.
  double ref_gyro_deg[3] = {0.0, 0.0, 0.0};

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
/// timing (early / as given / late), IMU lag, the aligned tilt by time scale, initial rest,
/// each with its caption.
std::string FormatBroadDiagnostics(const std::vector<BroadDiagnosticsRow>& rows);

}  // namespace mimu::eval

#endif  // MIMU_EVAL_BROAD_DIAGNOSTICS_H_
