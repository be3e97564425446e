#include "eval/aligned_scoring.h"

#include "core/error.h"
#include "core/signal.h"

namespace mimu::eval {

ScoringAlignment AlignForScoring(const ImuLog& imu, const Trajectory& estimate,
                                 const Trajectory& reference, const VecX& mask,
                                 const std::string& source) {
  ScoringAlignment a;
  ImuLog on_t = imu;
  on_t.t = reference.t;  // the callers check that the timestamps agree
  a.lag = calib::EstimateTimeOffset(on_t, reference, mask);
  if (!a.lag.estimated) {
    throw Error(source + ": aligned scoring: no time offset could be estimated: " + a.lag.why);
  }
  // The estimate lives on the IMU's time base: its sample k describes the reference at
  // t_k − lag.
  const VecX shifted = estimate.t.array() - a.lag.offset_s;
  a.reference = ResampleOrientation(reference, shifted);
  a.reference.t = estimate.t;
  VecX sel(estimate.size());
  for (int k = 0; k < estimate.size(); ++k) {
    sel[k] = (mask.size() == 0 || (std::isfinite(mask[k]) && mask[k] != 0.0)) ? 1.0 : 0.0;
  }
  a.fit = calib::FitConstantRotations(estimate, a.reference, sel);
  return a;
}

}  // namespace mimu::eval
