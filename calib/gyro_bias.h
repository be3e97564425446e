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

/// StaticDetectionParams with min_duration_s = 1 s (see GyroBiasParams::detection).
inline StaticDetectionParams CalibrationRestDetection() {
  StaticDetectionParams d;
  d.min_duration_s = 1.0;
  return d;
}

struct GyroBiasParams {
  /// Rest detection (core/signal.h): its defaults (Fan et al. 2018 Eq. 12) except
  /// min_duration_s = 1 s instead of 2 s, since a calibration routine holds each pose for a
  /// couple of seconds (the simulated one for 2 s, which the 2 s rule often misses).
  StaticDetectionParams detection = CalibrationRestDetection();
  /// Samples dropped at each end of a detected interval, s; default 0.3. The detector's 3 °/s
  /// threshold lets in the slow start and end of the moves around a pose (a min-jerk move
  /// stays below 3 % of its peak rate for about a tenth of its duration), whose rotation would
  /// otherwise add to the bias.
  double edge_trim_s = 0.3;

  template <class V>
  void Visit(V& v) {
    v.Section("static_detection", &detection);
    v("edge_trim_s", &edge_trim_s, io::AtLeast(0.0));
  }
};

/// Throws mimu::Error "gyroscope bias refused: no static interval ..." when the detector finds
/// none (the log never rests for `detection.min_duration_s`), or none is left after the trim.
GyroBiasEstimate EstimateGyroBias(const ImuLog& raw, const GyroBiasParams& params = {});

}  // namespace mimu::calib

#endif  // MIMU_CALIB_GYRO_BIAS_H_
