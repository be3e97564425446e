// The interface every online orientation filter of mimukit implements (filter.h lists them and
// builds them from a typed config): one sample in, q_ES and per-sample diagnostics out, and the
// TRIAD initialisation they share.
//
// Every filter reports q_ES (sensor -> ENU earth, Hamilton, core/conventions.h). The sequence
// convention is the toolkit's: after Update() with gyro sample k, q() is q_k, the orientation at
// t_k after applying sample k (q_k = q_{k-1} ⊗ Exp(ω_k Δt) plus the filter's correction), so a
// filter whose corrections are off reproduces IntegrateGyroStep() exactly.
#ifndef MIMU_FILTERS_ORIENTATION_FILTER_H_
#define MIMU_FILTERS_ORIENTATION_FILTER_H_

#include "core/conventions.h"

namespace mimu::filters {

/// Per-sample outputs besides the orientation: what the filter did with this sample.
struct FilterDiagnostics {
  /// The magnetometer sample was given but not used (threshold rejection or dwell time).
  bool mag_rejected = false;
  /// The accelerometer sample was given but not used (or de-weighted) as an inclination
  /// reference because it deviated from gravity.
  bool acc_rejected = false;
  /// Current gyroscope bias estimate, rad/s, sensor frame (subtracted from the raw rate).
  Vec3 gyr_bias = Vec3::Zero();
};

/// One online orientation filter. Not thread-safe; one instance per sensor stream.
class OrientationFilter {
 public:
  virtual ~OrientationFilter() = default;
  /// Initialises the orientation from one accelerometer (m/s²) and optionally magnetometer
  /// sample (TRIAD with gravity dominant; heading 0 when mag is nullptr).
  virtual void Initialize(const Vec3& acc, const Vec3* mag) = 0;
  /// Initialises the orientation to a given q_ES.
  virtual void Initialize(const Quat& q_es) = 0;
  /// Processes sample k: gyr rad/s, acc m/s², mag in the log's units (µT or a.u.) or nullptr
  /// when there is none; moves q from q_{k−1} to q_k. Initialize() sets the orientation of the
  /// sample it is called at, so the first Update() after it is for the next sample. If not yet
  /// initialised, this call only initialises from acc/mag (q_k = TRIAD of this sample). A zero
  /// acc (or mag) vector means "no sample": that correction is skipped, so
  /// Update(ω, 0, nullptr) is pure gyro integration.
  virtual void Update(const Vec3& gyr, const Vec3& acc, const Vec3* mag) = 0;
  /// Current orientation q_ES (unit).
  virtual Quat q() const = 0;
  virtual const FilterDiagnostics& diagnostics() const = 0;
};

/// Orientation from one gravity and one magnetic vector (sensor frame, any scale), TRIAD with
/// gravity dominant (Eq. 1–4): inclination from acc alone, heading from the horizontal part of
/// mag (yaw 0 when mag is nullptr or parallel to acc). Returns q_ES.
Quat QuatFromAccMag(const Vec3& acc, const Vec3* mag);

}  // namespace mimu::filters

#endif  // MIMU_FILTERS_ORIENTATION_FILTER_H_
