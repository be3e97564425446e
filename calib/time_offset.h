// Time offset between an IMU log and an orientation reference that is already sampled on the
// IMU's timestamps (BROAD's optical reference, or a mocap trajectory carried onto them): the
// alignment's body and time fit (calib/alignment.h AlignBody) with the reference as the mocap
// and the IMU's clock as its clock, so the toolkit has one time-offset mechanism. The rotation
// between the reference's sensor frame and the IMU's, and the gyro bias, are fitted with it
// rather than assumed away.
//
// Reported as the IMU's lag: IMU sample k describes the reference at t_k − offset, i.e.
// offset = −τ of t_ref = t_imu + τ. No estimator that sees only the IMU can remove such an
// offset: every IMU channel shares it, and it shows only against the reference. It matters for
// scoring, since at 5 rad/s a 2.5 ms offset is 0.7° of orientation error that no filter can
// avoid.
#ifndef MIMU_CALIB_TIME_OFFSET_H_
#define MIMU_CALIB_TIME_OFFSET_H_

#include <string>

#include "calib/alignment.h"
#include "core/types.h"

namespace mimu::calib {

struct TimeOffsetEstimate {
  bool estimated = false;  ///< false: the fit refused (too little rotation, or too few samples)
  std::string why;         ///< the refusal when not estimated
  /// The IMU lags the reference by this, s: IMU sample k describes the reference at t_k − offset.
  double offset_s = 0.0;
  double offset_samples = 0.0;  ///< the same in samples of the mean IMU interval
  int samples = 0;              ///< reference samples whose rates entered the fit
  BodyAlignment body;           ///< the whole fit (rotation, bias, standard errors, residuals)
};

/// Parameters of the lag search against a reference that is said to be synchronised: the
/// alignment's defaults with the offset searched within ±1 s.
BodyAlignmentParams ReferenceLagParams();

/// Estimates how much `imu` lags `reference`. The reference must have the IMU's size and
/// timestamps (NaN rows are gaps and are skipped); `mask`, if non-empty (size n), limits the
/// fit to samples where it is finite and nonzero (as eval/metrics' masks). Throws mimu::Error
/// on an invalid log or reference, mismatched sizes or timestamps, or a parameter out of range;
/// a log the fit cannot align returns estimated = false with the reason.
TimeOffsetEstimate EstimateTimeOffset(const ImuLog& imu, const Trajectory& reference,
                                      const VecX& mask = VecX(),
                                      const BodyAlignmentParams& params = ReferenceLagParams());

}  // namespace mimu::calib

#endif  // MIMU_CALIB_TIME_OFFSET_H_
