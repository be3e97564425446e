// Long logs for the smoother's benchmarks: a log repeated forward on continuous timestamps.
// Forward copies, not time-reversed ones: played backwards a magnetometer that lags the gyro
// leads it (docs/tuning.md, "Simulator and evaluation").
#ifndef MIMU_BENCH_SMOOTHER_REPEAT_LOG_H_
#define MIMU_BENCH_SMOOTHER_REPEAT_LOG_H_

#include <algorithm>

#include "core/types.h"

namespace mimu::bench {

/// Appends the first `count` samples of `src` to `out`, on timestamps continuing from out's
/// last one with the source's mean sample interval.
inline void AppendSamples(const ImuLog& src, int count, ImuLog* out) {
  const int n0 = out->size();
  const double dt = src.MeanDt();
  const double t0 = n0 == 0 ? src.t[0] : out->t[n0 - 1] + dt;
  out->t.conservativeResize(n0 + count);
  out->gyr.conservativeResize(n0 + count, 3);
  out->acc.conservativeResize(n0 + count, 3);
  out->mag.conservativeResize(n0 + count, 3);
  for (int i = 0; i < count; ++i) {
    out->t[n0 + i] = t0 + i * dt;
    out->gyr.row(n0 + i) = src.gyr.row(i);
    out->acc.row(n0 + i) = src.acc.row(i);
    out->mag.row(n0 + i) = src.mag.row(i);
  }
}

/// The first `n` samples of `base` repeated forward (n may exceed base.size()).
inline ImuLog RepeatForward(const ImuLog& base, int n) {
  ImuLog log;
  while (log.size() < n) AppendSamples(base, std::min(base.size(), n - log.size()), &log);
  return log;
}

}  // namespace mimu::bench

#endif  // MIMU_BENCH_SMOOTHER_REPEAT_LOG_H_
