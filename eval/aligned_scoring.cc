#include "eval/aligned_scoring.h"

#include <cmath>
#include <utility>

#include "core/error.h"
#include "core/signal.h"

namespace mimu::eval {

ReferenceAtLag ReadReferenceAtImuLag(const ImuLog& imu, const Trajectory& reference,
                                     const Trajectory& source, const VecX& mask,
                                     const std::string& name) {
  ReferenceAtLag r;
  r.lag = calib::EstimateTimeOffset(imu, reference, mask);
  if (!r.lag.estimated) {
    throw Error(name + ": no time offset could be estimated: " + r.lag.why);
  }
  // The estimate lives on the IMU's time base: its sample k describes the reference at
  // t_k − lag.
  const VecX shifted = reference.t.array() - r.lag.offset_s;
  r.reference = ResampleOrientation(source, shifted);
  r.reference.t = reference.t;
  return r;
}

ScoringAlignment AlignForScoring(const ImuLog& imu, const Trajectory& estimate,
                                 const Trajectory& reference, const Trajectory& source,
                                 const VecX& mask, const std::string& name) {
  ReferenceAtLag at = ReadReferenceAtImuLag(imu, reference, source, mask, name);
  ScoringAlignment a;
  a.lag = std::move(at.lag);
  a.reference = std::move(at.reference);
  VecX sel(estimate.size());
  for (int k = 0; k < estimate.size(); ++k) {
    sel[k] = (mask.size() == 0 || (std::isfinite(mask[k]) && mask[k] != 0.0)) ? 1.0 : 0.0;
  }
  a.fit = calib::FitConstantRotations(estimate, a.reference, sel);
  return a;
}

OrientationMetrics ScoreEstimate(const ScoreRequest& q) {
  // Timestamps that went through decimal text may differ in the last digits only.
  constexpr double kSameTimestampTolerance_s = 1e-9;
  auto opt = [&q](const std::string& cli) {
    if (!q.python_names) return "--" + cli;
    std::string p = cli;
    for (char& c : p) c = c == '-' ? '_' : c;
    return p;
  };
  const Trajectory& est = q.estimate;
  // Scores are evaluated on the estimate's timestamps; the reference is resampled (slerp, gaps
  // stay gaps) and its movement flag carried by the nearer sample.
  Trajectory ref = ResampleOrientation(q.reference, est.t);
  if (q.mask != "movement" && q.mask != "all" && q.mask != "auto") {
    throw Error(opt("mask") + " must be 'auto', 'movement' or 'all', got '" + q.mask + "'");
  }
  ImuLog imu;
  if (q.imu != nullptr) {
    imu = *q.imu;
    if (imu.size() != est.size() ||
        !((imu.t - est.t).cwiseAbs().maxCoeff() <= kSameTimestampTolerance_s)) {
      throw Error(q.imu_name + ": " + opt("imu") + " must be on the estimate's timestamps (" +
                  std::to_string(imu.size()) + " samples vs " + std::to_string(est.size()) +
                  " in " + q.estimate_name + ")");
    }
  }
  const bool movement =
      q.mask == "movement" || (q.mask == "auto" && q.reference.extra.Has("movement"));
  VecX mask;
  if (movement) {
    MovementMask(q.reference, q.reference_name);  // error if the column is missing
    mask = MovementMask(ref, q.reference_name);
  }
  // The estimate lives on the IMU's time base, so it is compared with the reference at the
  // instants its samples describe, t_k − lag; `aligned` also removes the constant rotations.
  double time_offset_s = 0.0;
  Trajectory scored = est;
  ScoringAlignment alignment;
  if (q.remove_time_offset || q.aligned) {
    const std::string option = opt(q.aligned ? "aligned" : "remove-time-offset");
    if (q.imu == nullptr) throw Error(option + " needs " + opt("imu") + " (the gyro log)");
    imu.t = est.t;  // equal within kSameTimestampTolerance_s
    const std::string name = q.imu_name + ": " + option + " against " + q.reference_name;
    if (q.aligned) {
      alignment = AlignForScoring(imu, est, ref, q.reference, mask, name);
      ref = alignment.reference;
      scored = alignment.fit.corrected;
      time_offset_s = alignment.lag.offset_s;
    } else {
      ReferenceAtLag at = ReadReferenceAtImuLag(imu, ref, q.reference, mask, name);
      ref = std::move(at.reference);
      time_offset_s = at.lag.offset_s;
    }
    if (movement) mask = MovementMask(ref, q.reference_name);
  }
  // ω for the static/dynamic split: the gyro log when given (the paper's choice), else the
  // resampled reference's own rotation rate.
  const MatX3 omega = q.imu != nullptr ? imu.gyr : AngularVelocityFromOrientation(ref);
  ScoreOptions so;
  so.remove_heading_offset = q.remove_heading_offset;
  OrientationMetrics m = ScoreOrientation(scored, ref, mask, omega, so);
  m.time_offset_removed = q.remove_time_offset || q.aligned;
  m.time_offset_s = time_offset_s;
  if (q.aligned) {
    m.constant_rotations_removed = true;
    m.earth_rotation_deg = alignment.fit.earth_rotvec * kRadToDeg;
    m.sensor_rotation_deg = alignment.fit.sensor_rotvec * kRadToDeg;
  }
  if (m.all.samples == 0) {
    throw Error(q.estimate_name + ": no sample could be scored against " + q.reference_name +
                " (no overlap in time, or the mask/reference select nothing)");
  }
  return m;
}

}  // namespace mimu::eval
