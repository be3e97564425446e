// Aligned scoring (issue 14): an estimate scored after removing what only the reference can
// show, beside the as-given figures (which stay the default and comparable with published
// BROAD numbers). First the IMU's lag behind the reference, from the gyro against the
// reference's rates (calib/time_offset.h: the alignment's body/time fit), by reading the
// reference at t − lag; then the constant earth-frame and sensor-frame rotations that best fit
// the estimate to that reference over the mask (calib::FitConstantRotations), removed from the
// estimate. This is the procedure of ../shared/broad/README.md's "reference aligned" table.
#ifndef MIMU_EVAL_ALIGNED_SCORING_H_
#define MIMU_EVAL_ALIGNED_SCORING_H_

#include "calib/alignment.h"
#include "calib/time_offset.h"
#include "core/types.h"

namespace mimu::eval {

struct ScoringAlignment {
  calib::TimeOffsetEstimate lag;  ///< the IMU's lag behind the reference
  Trajectory reference;           ///< the reference read at t − lag, on the estimate's t
  calib::ConstantRotations fit;   ///< fit.corrected: the estimate with the rotations removed
};

/// Aligns `reference` (on the estimate's timestamps, `movement` etc. carried) to `estimate`
/// using `imu`'s gyro (on the same timestamps), over the samples where `mask` is finite and
/// nonzero (empty: all). Throws mimu::Error naming `source` when no lag can be estimated.
ScoringAlignment AlignForScoring(const ImuLog& imu, const Trajectory& estimate,
                                 const Trajectory& reference, const VecX& mask,
                                 const std::string& source);

}  // namespace mimu::eval

#endif  // MIMU_EVAL_ALIGNED_SCORING_H_
