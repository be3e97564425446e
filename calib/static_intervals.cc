#include "calib/static_intervals.h"

#include <cmath>

namespace mimu::calib {

std::vector<StaticInterval> TrimmedStaticIntervals(const ImuLog& raw,
                                                   const StaticDetectionParams& detection,
                                                   double edge_trim_s) {
  std::vector<StaticInterval> out;
  if (raw.size() < 2) return out;
  const int trim = static_cast<int>(std::lround(edge_trim_s / raw.MeanDt()));
  for (const SampleInterval& s : DetectStaticIntervals(raw, detection)) {
    SampleInterval t = s;
    t.begin += trim;
    t.end -= trim;
    if (t.size() < kMinStaticSamples) continue;
    out.push_back({s, t});
  }
  return out;
}

}  // namespace mimu::calib
