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

}  // namespace mimu::eval
