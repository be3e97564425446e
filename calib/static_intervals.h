// The static intervals the calibration uses (core/signal.h DetectStaticIntervals, the one rest
// detector), each trimmed at both ends: the detector's gyro threshold lets in the slow ends of
// the moves around a pose. Shared by the gyro bias, the accelerometer fit and the gyro scale.
#ifndef MIMU_CALIB_STATIC_INTERVALS_H_
#define MIMU_CALIB_STATIC_INTERVALS_H_

#include <vector>

#include "core/params.h"
#include "core/signal.h"
#include "core/types.h"

namespace mimu::calib {

/// A trimmed interval shorter than this is not used, samples (too few for a mean).
constexpr int kMinStaticSamples = 10;

/// The static poses of a calibration log, shared by the gyro bias, the accelerometer fit and the
/// gyro scale (key "static_poses" of the calibration params).
struct StaticPoseParams {
  /// Rest detection (core/signal.h): its defaults (Fan et al. 2018 Eq. 12) except
  /// min_duration_s = 1 s instead of 2 s, since a calibration routine holds each pose for a
  /// couple of seconds (the simulated one for 2 s, which the 2 s rule often misses).
  StaticDetectionParams detection = [] {
    StaticDetectionParams d;
    d.min_duration_s = 1.0;
    return d;
  }();
  /// Samples dropped at each end of a detected interval, s; default 0.3. The detector's 3 °/s
  /// threshold lets in the slow start and end of the moves around a pose (a min-jerk move
  /// stays below 3 % of its peak rate for about a tenth of its duration), whose rotation would
  /// otherwise add to the bias and tilt the pose's up direction.
  double edge_trim_s = 0.3;

  template <class V>
  void Visit(V& v) {
    v.Section("detection", &detection);
    v("edge_trim_s", &edge_trim_s, io::AtLeast(0.0));
  }
};

struct StaticInterval {
  SampleInterval full;     ///< as detected
  SampleInterval trimmed;  ///< `full` shortened by the edge trim at both ends
};

/// The detected static intervals of `raw` whose trimmed part (edge_trim_s off each end) keeps
/// at least kMinStaticSamples samples, in time order; none for fewer than 2 samples.
std::vector<StaticInterval> TrimmedStaticIntervals(const ImuLog& raw, const StaticPoseParams& p);

}  // namespace mimu::calib

#endif  // MIMU_CALIB_STATIC_INTERVALS_H_
