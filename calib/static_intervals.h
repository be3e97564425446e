// The static intervals the calibration uses (core/signal.h DetectStaticIntervals, the one rest
// detector), each trimmed at both ends: the detector's gyro threshold lets in the slow ends of
// the moves around a pose. Shared by the gyro bias, the accelerometer fit and the gyro scale.
#ifndef MIMU_CALIB_STATIC_INTERVALS_H_
#define MIMU_CALIB_STATIC_INTERVALS_H_

#include <vector>

#include "core/signal.h"
#include "core/types.h"

namespace mimu::calib {

/// A trimmed interval shorter than this is not used, samples (too few for a mean).
constexpr int kMinStaticSamples = 10;

struct StaticInterval {
  SampleInterval full;     ///< as detected
  SampleInterval trimmed;  ///< `full` shortened by the edge trim at both ends
};

/// The detected static intervals of `raw` whose trimmed part (edge_trim_s, s, off each end)
/// keeps at least kMinStaticSamples samples, in time order; none for fewer than 2 samples.
std::vector<StaticInterval> TrimmedStaticIntervals(const ImuLog& raw,
                                                   const StaticDetectionParams& detection,
                                                   double edge_trim_s);

}  // namespace mimu::calib

#endif  // MIMU_CALIB_STATIC_INTERVALS_H_
