#include "calib/static_intervals.h"

#include <cmath>

namespace mimu::calib {

std::vector<StaticInterval> TrimmedStaticIntervals(const ImuLog& raw, const StaticPoseParams& p) {
  std::vector<StaticInterval> out;
  if (raw.size() < 2) return out;
  const int trim = static_cast<int>(std::lround(p.edge_trim_s / raw.MeanDt()));
  for (const SampleInterval& s : DetectStaticIntervals(raw, p.detection)) {
    SampleInterval t = s;
    t.begin += trim;
    t.end -= trim;
    if (t.size() < kMinStaticSamples) continue;
    out.push_back({s, t});
  }
  return out;
}

}  // namespace mimu::calib
