// Magnetometer-to-gyro latency: estimated from the log itself and compensated before the
// smoother uses the magnetometer.
//
// Many MIMUs sample or filter the magnetometer differently from the gyro, so its samples
// describe the field some milliseconds before the gyro sample with the same index. During
// fast rotation that lag turns into heading error: at 5 rad/s, 16 ms is 4.6°. On BROAD the
// magnetometer's heading spread (against the optical reference, |ω| > 2 rad/s) falls from
// about 8° to 3° when its samples are read 4–5 samples (≈ 16 ms) later, so the smoother
// would otherwise have to distrust the magnetometer in all fast motion.
//
// The lag is observable from the IMU alone. Over a short window the gyro carries orientation
// to a fraction of a degree, and the earth-frame field R(t) m(t + τ) is constant only for the
// right τ. The estimate minimises, over a grid of candidate lags, the sum over rotating,
// undisturbed windows of the log of each window's earth-frame field scatter. The log makes every
// window count alike, so a disturbed window with a large scatter cannot dominate.
#ifndef MIMU_SMOOTHER_MAG_DELAY_H_
#define MIMU_SMOOTHER_MAG_DELAY_H_

#include "core/params.h"
#include "core/types.h"

namespace mimu::smoother {

struct MagDelayEstimate {
  double delay_s = 0.0;       ///< the magnetometer lags the gyro by this (0 when not estimated)
  bool estimated = false;     ///< false: too little rotation, or no clear minimum
  int windows = 0;            ///< rotating windows used
  double cost_at_zero = 0.0;  ///< mean log scatter at τ = 0 and at the best lag evaluated
  double cost_at_best = 0.0;
};

struct MagDelayParams {
  double max_delay_s = 0.05;  ///< search range ±max_delay_s, s (default 0.05)
  double window_s = 0.5;      ///< window length, s (default 0.5)
  double min_rate = 1.0;      ///< a window is used when its mean |ω| exceeds this, rad/s
  int min_windows = 10;       ///< fewer rotating windows: no estimate (default 10)
  /// A window is used when every sample's field magnitude is within this fraction of the
  /// log's median magnitude (default 0.1).
  double max_norm_deviation = 0.1;
  /// The minimum must improve the mean log scatter by at least this over τ = 0 (0.05 is a 5 %
  /// smaller scatter); otherwise the lag is taken as 0.
  double min_improvement = 0.05;

  template <class V>
  void Visit(V& v) {
    v("max_delay_s", &max_delay_s, io::Positive());
    v("window_s", &window_s, io::Positive());
    v("min_rate", &min_rate, io::AtLeast(0.0));
    v("min_windows", &min_windows, io::AtLeast(1));
    v("max_norm_deviation", &max_norm_deviation, io::Positive());
    v("min_improvement", &min_improvement, io::AtLeast(0.0));
  }
};

/// Estimates the lag of log.mag behind log.gyr (requires a magnetometer).
MagDelayEstimate EstimateMagDelay(const ImuLog& log, const MagDelayParams& p = {});

/// The magnetometer read `delay_s` later: sample k becomes m(t_k + delay_s), linearly
/// interpolated, held at the log's ends.
MatX3 ShiftMagnetometer(const ImuLog& log, double delay_s);

}  // namespace mimu::smoother

#endif  // MIMU_SMOOTHER_MAG_DELAY_H_
