// Motion model: the truth is the exact integral of the gyro signal in the toolkit's sequence
// convention, planned segments end where they promise, the specific force is the second
// derivative of position minus gravity.
#include "sim/motion.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/conventions.h"
#include "sim/scenarios.h"
#include "tests/sim/sim_test_helpers.h"

namespace mimu::sim {
namespace {

using testing::IdealParams;
using testing::IntegrateGyro;

// Issue 3: "noise-free gyro integrates to the truth within 1e-6 rad over 60 s", at the
// paper's 100 Hz and BROAD's 285.714 Hz, for the scenarios with the most rotation.
TEST(SimMotionTest, NoiseFreeGyroIntegratesToTruth) {
  for (double rate : {100.0, 2000.0 / 7.0}) {
    for (const char* name : {"A", "E60", "calibration", "alignment"}) {
      SimParams p = IdealParams(name);
      p.rate_hz = rate;
      const SimOutput out = RunScenario(ParseScenario(name), 11, p, 60.0);
      ASSERT_EQ(out.imu.size(), static_cast<int>(std::llround(60.0 * rate)) + 1);
      const auto q = IntegrateGyro(out.imu, out.truth.q(0));
      double max_err = 0.0, max_err_shifted = 0.0;
      Quat shifted = out.truth.q(0);
      for (int k = 1; k < out.imu.size(); ++k) {
        max_err = std::max(max_err, AngleBetween(q[k], out.truth.q(k)));
        // The off-by-one convention (sample k applied to reach q_{k-1}) must be detectably
        // wrong, otherwise the check above would not test the convention.
        if (k + 1 < out.imu.size()) {
          shifted = IntegrateGyroStep(shifted, out.imu.gyr.row(k + 1).transpose(),
                                      out.imu.t[k] - out.imu.t[k - 1]);
          max_err_shifted = std::max(max_err_shifted, AngleBetween(shifted, out.truth.q(k)));
        }
      }
      EXPECT_LT(max_err, 1e-6) << name << " at " << rate << " Hz";
      EXPECT_GT(max_err_shifted, 1e-3) << name << " at " << rate << " Hz";
      // The motion is not trivial: the sensor turns by more than 45° somewhere.
      double max_turn = 0.0;
      for (int k = 0; k < out.imu.size(); ++k) {
        max_turn = std::max(max_turn, AngleBetween(out.truth.q(k), out.truth.q(0)));
      }
      EXPECT_GT(max_turn, kPi / 4) << name;
    }
  }
}

TEST(SimMotionTest, RotateByEndsOnTargetAndOscillationReturns) {
  MotionParams mp;
  MotionPlan plan(mp, Vec3::Zero(), 1, 0);
  const Vec3 rotvec(0.7, -1.9, 0.4);  // 2.06 rad
  plan.Static(1.0);
  plan.RotateBy(rotvec, 2.3);
  plan.Static(1.0);
  plan.Oscillate(Vec3(1, 1, 0), 1.0, 0.5, 3);
  plan.Static(1.0);
  const Quat q0 = QuatFromEulerZyx(0.1, -0.2, 2.5);
  const TrueMotion m = plan.Sample(100.0, plan.duration(), q0);
  const int k_after_rotate = static_cast<int>(std::llround(3.3 * 100.0)) + 10;
  EXPECT_LT(AngleBetween(m.q(k_after_rotate), q0 * QuatExp(rotvec)), 1e-12);
  EXPECT_LT(AngleBetween(m.q(m.size() - 1), q0 * QuatExp(rotvec)), 1e-12);
  // The minimum-jerk peak rate is 15/8 of the mean rate (angle / duration).
  double peak = 0.0;
  for (int k = 0; k < k_after_rotate; ++k) peak = std::max(peak, m.omega.row(k).norm());
  EXPECT_NEAR(peak, 15.0 / 8.0 * rotvec.norm() / 2.3, 1e-3);
  // Static segments are flagged at rest, rotating ones are not.
  EXPECT_EQ(m.rest[50], 1.0);
  EXPECT_EQ(m.rest[200], 0.0);
}

TEST(SimMotionTest, ManualRotationHasTheRequestedRmsSpeed) {
  MotionParams mp;
  for (uint64_t seed : {1, 2, 3}) {
    MotionPlan plan(mp, Vec3::Zero(), seed, 0);
    const double target = 90.0 * kDegToRad;
    plan.ManualRotation(300.0, target, MotionPlan::Sway::kOff);
    const TrueMotion m = plan.Sample(100.0, plan.duration(), Quat::Identity());
    double sum = 0.0;
    for (int k = 0; k < m.size(); ++k) sum += m.omega.row(k).squaredNorm();
    const double rms = std::sqrt(sum / m.size());
    // Time average of a sum of sinusoids = Σ|c_j|²/2 up to cross terms of order
    // 1/(T Δf) and the 2·0.5 s fade; 10 % covers them over 300 s.
    EXPECT_NEAR(rms / target, 1.0, 0.1) << "seed " << seed;
  }
}

// The specific force is derived from the analytic second derivative of position; check it
// against a finite second difference of the sampled positions of test E (moves P1↔P2 and sway).
TEST(SimMotionTest, SpecificForceMatchesSecondDifferenceOfPosition) {
  const SimOutput out = RunScenario(Scenario::kE10, 5, IdealParams("E10"));
  const TrueMotion& m = out.motion;
  const double dt = m.t[1] - m.t[0];
  double max_err = 0.0, max_acc = 0.0;
  int large = 0;
  for (int k = 1; k + 1 < m.size(); ++k) {
    const Vec3 a =
        (m.pos_enu.row(k + 1) - 2.0 * m.pos_enu.row(k) + m.pos_enu.row(k - 1)).transpose() /
        (dt * dt);
    const Vec3 f_expected = m.q(k).conjugate() * (a - GravityEnu());
    // The ideal accelerometer is the specific force.
    const Vec3 f = out.imu.acc.row(k).transpose();
    const double err = (f - f_expected).norm();
    max_err = std::max(max_err, err);
    large += err > 2e-3;
    max_acc = std::max(max_acc, a.norm());
  }
  // Truncation error of the central difference: dt²/12 · |p''''| ≲ 1e-3 m/s² on smooth parts;
  // where the jerk jumps (start/end of a minimum-jerk move, 60·1.5 m/(2 s)³ = 11 m/s³, and of
  // the sway fade) it is up to jump · dt / 6 ≈ 0.02 m/s², at a handful of samples.
  EXPECT_LT(max_err, 0.04);
  EXPECT_LT(large, 20);
  // The moves (1.5 m in 2 s, minimum jerk: peak 5.77·1.5/4 = 2.2 m/s²) are present.
  EXPECT_GT(max_acc, 2.0);
  // The sensor really went from P1 to P2 and back.
  const auto& e = out.params.scenario.e;
  double max_dist = 0.0;
  for (int k = 0; k < m.size(); ++k) {
    max_dist = std::max(max_dist, (m.pos_enu.row(k).transpose() - e.p1_enu_m).norm());
  }
  EXPECT_NEAR(max_dist, (e.p2_enu_m - e.p1_enu_m).norm(), 0.1);
  EXPECT_LT((m.pos_enu.row(m.size() - 1).transpose() - e.p1_enu_m).norm(), 1e-12);
}

TEST(SimMotionTest, OrientationAtInterpolatesWithTheSampleRate) {
  const SimOutput out = RunScenario(Scenario::kA, 3, IdealParams("A"), 30.0);
  const TrueMotion& m = out.motion;
  for (int k = 1; k < m.size(); k += 97) {
    EXPECT_LT(AngleBetween(m.OrientationAt(m.t[k]), m.q(k)), 1e-12);
    // Halfway: q_{k-1} ⊗ Exp(ω_k dt/2), i.e. half of the step's rotation.
    const double tm = 0.5 * (m.t[k - 1] + m.t[k]);
    const Quat half = m.OrientationAt(tm);
    EXPECT_NEAR(AngleBetween(half, m.q(k - 1)), 0.5 * AngleBetween(m.q(k), m.q(k - 1)), 1e-9);
  }
}

}  // namespace
}  // namespace mimu::sim
