// Gyroscope bias from the static intervals of a log (core/signal.h DetectStaticIntervals, the
// one rest detector): at rest the raw gyro reads its bias plus white noise, so the bias of an
// interval is its mean reading and its standard error the sample std over √n. The earth's
// rotation (up to 0.004 °/s, projected differently in each pose) is left in: on a real log it
// shifts each interval's bias by up to that and inflates the spread between intervals. The overall
// bias is the sample-weighted mean of the intervals; the spread of the intervals about it and the
// slope of a line through them against time show how much the bias drifted during the log.
#ifndef MIMU_CALIB_GYRO_BIAS_H_
#define MIMU_CALIB_GYRO_BIAS_H_

#include <vector>

#include "calib/static_intervals.h"
#include "core/signal.h"
#include "core/types.h"

namespace mimu::calib {

struct GyroBiasInterval {
  double t_begin = 0.0, t_end = 0.0;  ///< s, first and last sample
  int samples = 0;
  Vec3 bias = Vec3::Zero();       ///< mean raw gyro, rad/s
  Vec3 std_error = Vec3::Zero();  ///< rad/s
};

struct GyroBiasEstimate {
  Vec3 bias = Vec3::Zero();       ///< rad/s, sample-weighted mean of the intervals
  Vec3 std_error = Vec3::Zero();  ///< rad/s, of the weighted mean (white noise)
  std::vector<GyroBiasInterval> intervals;
  int static_samples = 0;
  /// Largest |interval bias − overall bias| over the intervals and axes, rad/s.
  double max_deviation_rad_s = 0.0;
  /// Least-squares slope of the interval biases against their mid time, rad/s per s (zero
  /// with fewer than two intervals).
  Vec3 drift_rad_s2 = Vec3::Zero();
};

/// Throws mimu::Error "gyroscope bias refused: no static interval ..." when the detector finds
/// none (the log never rests for `p.detection.min_duration_s`), or none is left after the trim.
GyroBiasEstimate EstimateGyroBias(const ImuLog& raw, const StaticPoseParams& p = {});

}  // namespace mimu::calib

#endif  // MIMU_CALIB_GYRO_BIAS_H_
