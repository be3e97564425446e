// Smooth() end to end on short noise-free logs whose answer is known by construction: the
// readings are generated from a true orientation sequence in the sequence convention
// (q_k = q_{k-1} ⊗ Exp(ω_k Δt), accelerometer R_k^T [0, 0, g], magnetometer R_k^T h_E with
// h_E = F [0, cos dip, −sin dip]: magnetic north along +y, the smoother's heading gauge), so
// the smoothed trajectory must reproduce it. Plus the documented input errors.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "core/conventions.h"
#include "core/error.h"
#include "smoother/smoother.h"
#include "tests/smoother/exact_log.h"

namespace mimu::smoother {
namespace {

using testing::ExactLog;
using testing::kFieldUt;
using testing::MakeExactLog;
using testing::MaxErrorDeg;

/// For exact data of a static (or purely yawing) sensor every factor vanishes at the truth,
/// so the solution is the truth up to the solver's tolerance (measured: < 1e-3°).
constexpr double kExactDeg = 0.01;

TEST(SmootherSmoothTest, StaticTiltedSensorIsRecoveredWithItsBias) {
  const Quat q_true = QuatFromEulerZyx(10.0 * kDegToRad, -20.0 * kDegToRad, 70.0 * kDegToRad);
  const Vec3 bias(0.004, -0.003, 0.005);  // rad/s, ~0.25 °/s per axis like the simulator's
  const ExactLog e = MakeExactLog(20.0, q_true, bias, [](double) -> Vec3 { return Vec3::Zero(); });
  const SmootherResult r = Smooth(e.log);
  ASSERT_EQ(r.trajectory.size(), e.log.size());
  EXPECT_LT(MaxErrorDeg(r.trajectory, e.q), kExactDeg);
  // A static sensor reads its bias: the smoothed bias is that reading, everywhere, up to the
  // pull of the weak prior toward the initial filter's estimate (measured 3.8e-6 rad/s).
  ASSERT_TRUE(r.trajectory.has_bias());
  EXPECT_LT((r.trajectory.gyr_bias.rowwise() - bias.transpose()).rowwise().norm().maxCoeff(), 2e-5);
  EXPECT_NEAR(r.summary.field_magnitude, kFieldUt, 1e-6 * kFieldUt);
  // The reference dip is read in the first 10 s with the initialisation filter's orientation
  // (stages.cc InitMagnetometer), not the solution's, so it carries that filter's tilt error while
  // it converges (measured 0.11° here, on exact data): bound at the 0.5° of sim_test.
  EXPECT_NEAR(r.summary.dip_deg, 60.0, 0.5);
  EXPECT_EQ(r.trajectory.extra.Find("mag_disturbed")->sum(), 0.0);
  EXPECT_EQ(r.trajectory.extra.Find("acc_disturbed")->sum(), 0.0);
  EXPECT_EQ(r.summary.rest_fraction, 1.0);
}

TEST(SmootherSmoothTest, SixAxisKeepsTheInitialHeadingGauge) {
  // Without a magnetometer the heading is pinned at the first knot's initial value, so only
  // the inclination is determined: compare with the heading of the first sample removed.
  const Quat q0 = QuatFromEulerZyx(15.0 * kDegToRad, 5.0 * kDegToRad, 100.0 * kDegToRad);
  // 4 s of yaw at 0.5 rad/s about the earth vertical: the sensor-frame rate q0* e_z is
  // constant, and gravity is unchanged by the rotation, so every factor is exact.
  const Vec3 yaw_rate = 0.5 * (q0.conjugate() * Vec3::UnitZ());
  ExactLog e = MakeExactLog(20.0, q0, Vec3::Zero(), [&](double t) -> Vec3 {
    return t > 12.0 && t < 16.0 ? yaw_rate : Vec3::Zero();
  });
  e.log.mag.resize(0, 3);
  const SmootherResult r = Smooth(e.log);
  const Quat offset = r.trajectory.q(0) * e.q[0].conjugate();  // earth-frame heading offset
  const Vec3 axis = QuatLog(offset);
  EXPECT_LT(axis.head<2>().norm() * kRadToDeg, kExactDeg) << "not a pure heading offset";
  std::vector<Quat> shifted(e.q.size());
  for (size_t k = 0; k < e.q.size(); ++k) shifted[k] = offset * e.q[k];
  EXPECT_LT(MaxErrorDeg(r.trajectory, shifted), kExactDeg);
  EXPECT_EQ(r.summary.field_magnitude, 0.0);
}

TEST(SmootherSmoothTest, RejectsShortAndInvalidLogs) {
  const ExactLog e = MakeExactLog(0.08, Quat::Identity(), Vec3::Zero(),
                                  [](double) -> Vec3 { return Vec3::Zero(); });
  ASSERT_EQ(e.log.size(), 9);
  EXPECT_THROW(Smooth(e.log), Error);  // "needs at least 10 samples"
  ExactLog ok = MakeExactLog(1.0, Quat::Identity(), Vec3::Zero(),
                             [](double) -> Vec3 { return Vec3::Zero(); });
  ok.log.acc(50, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(Smooth(ok.log), Error);
  ExactLog backwards = MakeExactLog(1.0, Quat::Identity(), Vec3::Zero(),
                                    [](double) -> Vec3 { return Vec3::Zero(); });
  backwards.log.t[60] = backwards.log.t[59];
  EXPECT_THROW(Smooth(backwards.log), Error);
}

TEST(SmootherSmoothTest, ParamsOutOfRangeAreAClearError) {
  // Params built in code (not read from JSON) are checked by Smooth() too.
  const ExactLog e = MakeExactLog(1.0, Quat::Identity(), Vec3::Zero(),
                                  [](double) -> Vec3 { return Vec3::Zero(); });
  SmootherParams p;
  p.knot_rate_hz = 0.0;
  try {
    Smooth(e.log, p);
    ADD_FAILURE() << "expected mimu::Error";
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("'knot_rate_hz' must be a positive number"),
              std::string::npos)
        << err.what();
  }
  p = SmootherParams();
  p.solver.max_iterations = 0;
  EXPECT_THROW(Smooth(e.log, p), Error);
}

TEST(SmootherSmoothTest, ZeroMagnetometerIsAClearError) {
  // A dead or absent magnetometer written as zeros: no reference field can be read, and the
  // detector's relative thresholds would divide by zero.
  ExactLog e = MakeExactLog(2.0, Quat::Identity(), Vec3::Zero(),
                            [](double) -> Vec3 { return Vec3::Zero(); });
  e.log.mag.setZero();
  try {
    Smooth(e.log);
    FAIL() << "no error for an all-zero magnetometer";
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("magnetometer reads zero"), std::string::npos)
        << err.what();
  }
  SmootherParams off;
  off.magnetometer.mode = MagMode::kOff;
  EXPECT_NO_THROW(Smooth(e.log, off));
}

}  // namespace
}  // namespace mimu::smoother
