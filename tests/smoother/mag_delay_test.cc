// Magnetometer latency (smoother/mag_delay.h): the interpolating shift on a hand-made ramp,
// the estimate on simulated logs whose magnetometer is delayed by a known amount (the
// simulator itself has none), and the smoother's compensation end to end.
#include "smoother/mag_delay.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/conventions.h"
#include "eval/metrics.h"
#include "sim/scenario_json.h"
#include "sim/scenarios.h"
#include "smoother/smoother.h"

namespace mimu::smoother {
namespace {

/// The estimate's tolerance: a quarter-sample grid refined by a parabola, so well below the
/// 2.5 ms grid step at the simulator's 100 Hz (errors measured when written: ≤ 0.1 ms).
constexpr double kDelayTolS = 0.5e-3;

ImuLog Calibrated(const std::string& scenario, uint64_t seed) {
  const sim::SimOutput s = sim::RunScenario(scenario, seed);
  return s.true_calibration.Apply(s.imu);
}

/// The log with its magnetometer lagging the gyro by delay_s: sample k reads m(t_k − delay).
ImuLog Delayed(ImuLog log, double delay_s) {
  log.mag = ShiftMagnetometer(log, -delay_s);
  return log;
}

TEST(MagDelayTest, ShiftInterpolatesAndHoldsTheEnds) {
  // A ramp m_x = 10 t on non-uniform timestamps: the shifted sample k must read 10 (t_k + τ).
  ImuLog log;
  const int n = 6;
  log.t.resize(n);
  log.t << 0.0, 0.1, 0.3, 0.4, 0.7, 0.8;
  log.gyr = MatX3::Zero(n, 3);
  log.acc = MatX3::Zero(n, 3);
  log.mag = MatX3::Zero(n, 3);
  for (int k = 0; k < n; ++k) log.mag(k, 0) = 10.0 * log.t[k];
  const MatX3 later = ShiftMagnetometer(log, 0.05);
  for (int k = 0; k + 1 < n; ++k) EXPECT_NEAR(later(k, 0), 10.0 * (log.t[k] + 0.05), 1e-12);
  EXPECT_DOUBLE_EQ(later(n - 1, 0), log.mag(n - 1, 0));  // past the end: held
  const MatX3 earlier = ShiftMagnetometer(log, -0.05);
  EXPECT_DOUBLE_EQ(earlier(0, 0), log.mag(0, 0));  // before the start: held
  for (int k = 1; k < n; ++k) EXPECT_NEAR(earlier(k, 0), 10.0 * (log.t[k] - 0.05), 1e-12);
  EXPECT_EQ(ShiftMagnetometer(log, 0.0), log.mag);
}

TEST(MagDelayTest, RecoversAKnownLagAndFindsNoneWhereThereIsNone) {
  const ImuLog log = Calibrated("calibration", 1);
  const MagDelayEstimate none = EstimateMagDelay(log);
  EXPECT_LT(std::abs(none.delay_s), kDelayTolS) << "windows " << none.windows;
  for (double lag : {0.008, 0.015, -0.01}) {
    const MagDelayEstimate e = EstimateMagDelay(Delayed(log, lag));
    EXPECT_TRUE(e.estimated) << "lag " << lag << ", windows " << e.windows;
    EXPECT_NEAR(e.delay_s, lag, kDelayTolS);
    EXPECT_LT(e.cost_at_best, e.cost_at_zero);
  }
}

TEST(MagDelayTest, NoEstimateWithoutRotation) {
  // Test B holds the sensor still while a magnet approaches: no rotating window.
  const MagDelayEstimate e = EstimateMagDelay(Delayed(Calibrated("B", 1), 0.015));
  EXPECT_FALSE(e.estimated);
  EXPECT_EQ(e.delay_s, 0.0);
}

TEST(MagDelayTest, NoEstimateWithAnEmptyRange) {
  // max_delay_s <= 0 leaves nothing to search: no estimate (not an abort).
  MagDelayParams p;
  p.max_delay_s = 0.0;
  const MagDelayEstimate e = EstimateMagDelay(Delayed(Calibrated("A", 1), 0.015), p);
  EXPECT_FALSE(e.estimated);
  EXPECT_EQ(e.delay_s, 0.0);
}

TEST(MagDelayTest, SmootherCompensatesALaggingMagnetometer) {
  // Test A with a magnetometer 20 ms late: the smoother reports the lag and its yaw stays as
  // good as on the undelayed log, better than with the compensation switched off.
  const sim::SimOutput s = sim::RunScenario("A", 1);
  const ImuLog clean = s.true_calibration.Apply(s.imu);
  const ImuLog late = Delayed(clean, 0.02);
  SmootherParams off;
  off.magnetometer.delay.fixed_s = 0.0;  // no compensation
  const SmootherResult r_clean = Smooth(clean);
  const SmootherResult r_late = Smooth(late);
  const SmootherResult r_off = Smooth(late, off);
  EXPECT_TRUE(r_late.summary.mag_delay_estimated);
  EXPECT_NEAR(r_late.summary.mag_delay_s, 0.02, kDelayTolS);
  const double yaw_clean = eval::ScoreOrientation(r_clean.trajectory, s.truth).all.yaw_deg;
  const double yaw_late = eval::ScoreOrientation(r_late.trajectory, s.truth).all.yaw_deg;
  const double yaw_off = eval::ScoreOrientation(r_off.trajectory, s.truth).all.yaw_deg;
  EXPECT_LT(yaw_late, yaw_off);
  EXPECT_LT(yaw_late, yaw_clean + 0.05);
  RecordProperty("yaw_clean_deg", std::to_string(yaw_clean));
  RecordProperty("yaw_late_deg", std::to_string(yaw_late));
  RecordProperty("yaw_off_deg", std::to_string(yaw_off));
  std::cout << "yaw RMSE: undelayed " << yaw_clean << ", 20 ms late compensated " << yaw_late
            << ", uncompensated " << yaw_off << " deg\n";
}

}  // namespace
}  // namespace mimu::smoother
