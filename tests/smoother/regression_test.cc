// Regression tests for smoother defects found while writing the suite (each was a failing test
// first; the comment says what was wrong and what changed).
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/conventions.h"
#include "core/error.h"
#include "smoother/preintegration.h"
#include "smoother/smoother.h"
#include "tests/smoother/exact_log.h"

namespace mimu::smoother {
namespace {

using testing::ExactLog;
using testing::MakeExactLog;
using testing::MaxErrorDeg;

const Quat kQ0 = QuatFromEulerZyx(-5.0 * kDegToRad, 8.0 * kDegToRad, -40.0 * kDegToRad);

Vec3 TumbleRate(double t) {
  return Vec3(0.8 * std::sin(1.3 * t), 0.6 * std::cos(0.9 * t), 1.2 * std::sin(0.5 * t));
}

// Accelerometer timing (preintegration.cc): the velocity increment rotated every accelerometer
// sample with the mid-interval orientation ΔR_{s0,s−½}, which is right for a sensor that
// averages over (t_{s-1}, t_s] but not for a point sample read at t_s in the orientation q_s
// (the simulator's model; this log's). Now an option: with acc_at_sample_time, for a sensor
// turning in gravity Σ ΔR_{s0,s} a_s Δt = R_{s0}^T [0,0,g] Δt exactly (the midpoint version was
// off by 0.75 % of g Δt at ~1.5 rad/s, 100 Hz).
TEST(SmootherRegressionTest, VelocityIncrementOfARotatingSensorInGravityIsExact) {
  const ExactLog e = MakeExactLog(1.0, kQ0, Vec3::Zero(),
                                  [](double t) -> Vec3 { return TumbleRate(t) + Vec3(1, 0, 0); });
  const int s0 = 10, s1 = 60;
  PreintegrationNoise point_sample;
  point_sample.acc_at_sample_time = true;
  const KnotInterval k = Preintegrate(e.log, s0, s1, Vec3::Zero(), point_sample);
  const Vec3 expected = e.q[s0].conjugate() * RestSpecificForceEnu() * k.dt;
  EXPECT_LT((k.dv - expected).norm(), 1e-3 * kGravity * k.dt)
      << "relative error " << (k.dv - expected).norm() / (kGravity * k.dt);
}

// The same end to end: on an exact log with an abrupt 8 s tumble every factor vanishes at the
// truth once the accelerometer timing matches the log's (0.15° with the mismatched model).
TEST(SmootherRegressionTest, RotatingExactLogIsRecoveredExactly) {
  const ExactLog e = MakeExactLog(25.0, kQ0, Vec3::Zero(), [](double t) -> Vec3 {
    return t >= 12.0 && t <= 20.0 ? TumbleRate(t) : Vec3::Zero();
  });
  SmootherParams p;
  p.noise.acc_at_sample_time = true;
  EXPECT_LT(MaxErrorDeg(Smooth(e.log, p).trajectory, e.q), 0.01);
}

// Rest factors (stages.cc DetectRest): rest is detected with |ω| < rest.detection
// gyr_norm_max_rad_s = 0.05 rad/s, but a rest interval's relative rotation gets σ = rest.sigma =
// 2e-4 rad per knot interval, so a motion that starts smoothly (sin fade-in) was partly frozen:
// 0.25° error on exact data. Rest intervals are now eroded by rest.margin_s at motion onsets.
TEST(SmootherRegressionTest, RestFactorsDoNotFreezeASlowOnset) {
  const ExactLog e = MakeExactLog(25.0, kQ0, Vec3::Zero(), [](double t) -> Vec3 {
    if (t < 12.0 || t > 20.0) return Vec3::Zero();
    return std::sin(kPi * (t - 12.0) / 8.0) * TumbleRate(t);
  });
  SmootherParams p;
  p.noise.acc_at_sample_time = true;
  EXPECT_LT(MaxErrorDeg(Smooth(e.log, p).trajectory, e.q), 0.05);
}

// Reference dip (stages.cc): it was read with the initialisation filter's orientation only;
// on an exact static log with 0.25 °/s gyro bias, Mahony's tilt error leaked into
// summary.dip_deg (59.887° for a true 60°). It is now re-read with the solved orientation.
TEST(SmootherRegressionTest, ReferenceDipOfAnExactStaticLogIsExact) {
  const Quat q = QuatFromEulerZyx(10.0 * kDegToRad, -20.0 * kDegToRad, 70.0 * kDegToRad);
  ExactLog e = MakeExactLog(20.0, q, Vec3::Zero(), [](double) -> Vec3 { return Vec3::Zero(); });
  e.log.gyr.rowwise() += Vec3(0.004, -0.003, 0.005).transpose();
  EXPECT_NEAR(Smooth(e.log).summary.dip_deg, 60.0, 0.01);
}

// The params regressions (unnamed keys, unvalidated loss scales and thresholds) are cases of
// tests/smoother/params_test.cc OutOfRangeIsAnErrorNamingTheKeyPathAndRange.

}  // namespace
}  // namespace mimu::smoother
