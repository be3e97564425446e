// Orientation error metrics: BROAD's (Laidig et al., Data 6(7):72, 2021, Section 4) and the
// Euler-angle metrics of Fan, Li, Liu 2018 (Sensors 18:76, Sections 3.1–3.5).
//
// BROAD. The error quaternion is expressed in the earth frame, q_err = q_est ⊗ q_ref*, and split
// into a heading part (rotation about the earth's vertical) and an inclination part:
//   total       e = 2·acos|w|
//   heading     e_h = 2·atan|z / w|
//   inclination e_i = 2·acos sqrt(w² + z²)
// (evaluated here in the equivalent atan2 forms, which keep full precision near 0). A trial's
// figure is the RMSE of each over the movement phase (movement == 1).
//
// Paper. Roll, pitch and yaw (ZYX, conventions.h) of estimate and reference are compared
// angle by angle, the difference wrapped to (−180°, 180°]; RMSEs are reported overall and split
// into static (|ω| < 20°/s) and dynamic (|ω| ≥ 20°/s) samples (Section 3.1, Test A). Test B–D
// use the maximum deviation of each Euler angle from its initial value (MaxEulerDeviation).
#ifndef MIMU_EVAL_METRICS_H_
#define MIMU_EVAL_METRICS_H_

#include <algorithm>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/conventions.h"
#include "core/types.h"

namespace mimu::eval {

/// Per-sample error angles (rad) of one estimate/reference pair, BROAD's decomposition.
struct QuatErrorAngles {
  double total = 0.0;        ///< 2·acos|w| of q_err = q_est ⊗ q_ref*
  double heading = 0.0;      ///< 2·atan|z/w|, in [0, π]
  double inclination = 0.0;  ///< 2·acos sqrt(w² + z²), in [0, π]
  /// Signed heading error 2·atan2(z, w) (w ≥ 0 hemisphere), in (−π, π]: the rotation about the
  /// earth z axis that the heading part of q_err applies.
  double heading_signed = 0.0;
};

/// BROAD's error angles of one sample (inputs need not be normalised).
QuatErrorAngles ErrorAngles(const Quat& q_est, const Quat& q_ref);

/// RMSEs over one set of samples (degrees), NaN when the set is empty.
struct RmseSet {
  double total_deg = 0.0;
  double heading_deg = 0.0;
  double inclination_deg = 0.0;
  double roll_deg = 0.0;
  double pitch_deg = 0.0;
  double yaw_deg = 0.0;
  int samples = 0;  ///< samples contributing to these RMSEs

  /// The largest of the roll, pitch and yaw RMSEs, deg (Table 5's headline for A and E).
  double max_rpy_deg() const { return std::max({roll_deg, pitch_deg, yaw_deg}); }
};

/// The scores of one estimate against one reference.
struct OrientationMetrics {
  RmseSet all;                    ///< every scored sample
  RmseSet static_;                ///< |ω| < static threshold (paper: 20°/s)
  RmseSet dynamic;                ///< |ω| ≥ static threshold
  int samples_in_mask = 0;        ///< samples selected by the mask
  int reference_nan_skipped = 0;  ///< of those, skipped because the reference is NaN (a gap)
  int estimate_nan_skipped = 0;   ///< of those, skipped because the estimate is NaN
  int omega_nan_skipped = 0;      ///< scored in `all` but in neither split (ω unknown)
  bool heading_offset_removed = false;
  double heading_offset_deg = 0.0;  ///< offset removed from the estimate's heading (0 if not)
  /// Set by callers that scored against a reference shifted by the IMU's estimated lag
  /// (calib/time_offset.h; `mimu score --remove-time-offset`): the lag removed, s.
  bool time_offset_removed = false;
  double time_offset_s = 0.0;
  /// Set by callers that scored after removing the constant earth- and sensor-frame rotations
  /// that best fit the estimate to the reference (eval/aligned_scoring.h): those rotations as
  /// rotation vectors, deg.
  bool constant_rotations_removed = false;
  Vec3 earth_rotation_deg = Vec3::Zero();
  Vec3 sensor_rotation_deg = Vec3::Zero();

  /// Flat JSON: total_rmse_deg, heading_rmse_deg, inclination_rmse_deg, roll_rmse_deg,
  /// pitch_rmse_deg, yaw_rmse_deg, the same with _static / _dynamic before _deg
  /// (e.g. roll_rmse_static_deg), samples, samples_static, samples_dynamic, samples_in_mask,
  /// reference_nan_skipped, estimate_nan_skipped, omega_nan_skipped, heading_offset_removed,
  /// heading_offset_deg, time_offset_removed, time_offset_s, constant_rotations_removed and
  /// (when removed) earth_rotation_deg, sensor_rotation_deg. NaN (an empty set) is written as
  /// null.
  nlohmann::json ToJson() const;
};

struct ScoreOptions {
  /// Remove a constant heading offset from the estimate before scoring (for 6-axis estimates,
  /// whose heading is arbitrary). The offset is the circular mean of the signed heading error
  /// over the scored samples, δ = atan2(Σ sin δ_k, Σ cos δ_k), and the estimate becomes
  /// Rz(−δ) ⊗ q_est. Inclination is unchanged by this (it is invariant to earth-z rotations).
  bool remove_heading_offset = false;
  /// Static/dynamic split on |ω|, rad/s. Default 20°/s (Fan et al. 2018, Section 3.1).
  double static_threshold_rad_s = 20.0 * kDegToRad;
};

/// Scores `estimate` against `reference`, both on the same N timestamps (row k against row k).
///   mask: N entries, nonzero = scored (e.g. BROAD's movement column); empty = all samples.
///   angular_velocity: N x 3 (rad/s) for the static/dynamic split, from the gyro log or
///     AngularVelocityFromOrientation(reference); 0 rows = derive it from the reference.
/// Samples with a NaN reference or estimate are skipped and counted. Throws mimu::Error when
/// sizes disagree.
OrientationMetrics ScoreOrientation(const Trajectory& estimate, const Trajectory& reference,
                                    const VecX& mask, const MatX3& angular_velocity,
                                    const ScoreOptions& options = {});
/// Convenience: all samples, ω from the reference.
OrientationMetrics ScoreOrientation(const Trajectory& estimate, const Trajectory& reference,
                                    const ScoreOptions& options = {});

/// The `movement` extra column of a reference (BROAD), or mimu::Error naming `source`.
VecX MovementMask(const Trajectory& reference, const std::string& source);

/// Mean of per-trial metrics (a BROAD group figure is the mean of its trials' RMSEs): each RMSE
/// is averaged over the trials where it is finite; counts are summed; heading_offset_deg is
/// the mean offset. Time offsets are per trial and not carried (time_offset_removed false).
OrientationMetrics MeanOfTrials(const std::vector<OrientationMetrics>& trials);

/// Maximum deviation of each Euler angle from its initial value over [t0, t1] (Fan et al.
/// 2018, Test B–D). The initial value is taken at the first non-NaN sample with t ≥ t0;
/// deviations are wrapped to (−180°, 180°] before taking |·|.
struct EulerDeviation {
  Vec3 max_abs_deg = Vec3::Zero();  ///< [roll, pitch, yaw]
  Vec3 initial_deg = Vec3::Zero();  ///< [roll, pitch, yaw] at the initial sample
  double t_initial = 0.0;
  int samples = 0;  ///< non-NaN samples in the window
  nlohmann::json ToJson() const;
};
/// Throws mimu::Error when the window holds no valid sample.
EulerDeviation MaxEulerDeviation(const Trajectory& estimate, double t0, double t1);

}  // namespace mimu::eval

#endif  // MIMU_EVAL_METRICS_H_
