// Calibration from a log (calib/calibrate.h, mag_ellipsoid.h, gyro_bias.h) on the simulated
// "calibration" scenario against the simulator's true calibration, on hand-made ellipsoids, and
// every refusal's message. Thresholds are the (issue 13, "Done when").
#include "calib/calibrate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "calib/mag_ellipsoid.h"
#include "core/conventions.h"
#include "core/error.h"
#include "eval/calibration_scoring.h"
#include "sim/scenarios.h"

namespace mimu::calib {
namespace {

using eval::CalibrationErrors;

void Print(const char* what, uint64_t seed, const CalibrationErrors& e) {
  std::printf("%s seed %llu: %s\n", what, static_cast<unsigned long long>(seed),
              eval::FormatCalibrationErrors(e).c_str());
}

/// Issue 13's thresholds, times `factor` (2 with disturbed samples).
void ExpectWithin(const CalibrationErrors& e, double factor) {
  EXPECT_LT(e.hard_iron_rel, 0.003 * factor);
  EXPECT_LT(e.soft_iron_rel, 0.005 * factor);
  EXPECT_LT(e.rotation_deg, 0.3 * factor);
  EXPECT_LT(e.dip_deg, 0.2 * factor);
  EXPECT_LT(e.gyro_bias_dps, 0.005 * factor);
  EXPECT_LT(e.direction_rms_deg, 0.3 * factor);
  // Against the true field the calibration's error adds to the noise floor (in quadrature).
  EXPECT_LT(e.direction_vs_field_deg, std::hypot(e.direction_floor_deg, 0.3 * factor));
  EXPECT_LT(e.norm_spread, 0.005 * factor);
}

TEST(CalibrateTest, SimulatedCalibrationScenarioRecoversTheTruth) {
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const sim::SimOutput sim = sim::RunScenario(sim::Scenario::kCalibration, seed);
    const CalibrationResult r = CalibrateFromLog(sim.imu, {});
    ASSERT_TRUE(r.mag.has_value());
    EXPECT_EQ(r.mag->type, MagFitType::kFull);  // auto: the routine determines everything
    const CalibrationErrors e = eval::CompareCalibration(r.calibration, sim);
    Print("clean", seed, e);
    ASSERT_TRUE(r.acc.has_value() && r.acc->ok) << r.acc->why_not;
    EXPECT_FALSE(r.gyro_scale.has_value());  // opt-in
    ExpectWithin(e, 1.0);
    EXPECT_LT(r.mag->norm_spread_after, r.mag->norm_spread_before);
  }
}

/// The gyro scale (opt-in) on a sensor with a large scale and misalignment error (2 %, 0.5 %
/// off-diagonal): recovered to well below the error itself. With the default sensor (0.1 %,
/// 0.1°) the error is of the order of the accelerometer's own misalignment against the gyro,
/// which the up directions cannot separate from it (docs/tuning.md).
TEST(CalibrateTest, GyroScaleFromRotationsBetweenPoses) {
  sim::SimParams p = sim::DefaultSimParams(sim::Scenario::kCalibration);
  Mat3 k;
  k << 1.02, 0.005, -0.004, -0.003, 0.985, 0.005, 0.004, -0.005, 1.01;
  p.sensor.gyroscope.sensitivity = k;
  const sim::SimOutput sim = sim::RunScenario(sim::Scenario::kCalibration, 1, p);
  CalibrateOptions opt;
  opt.gyro_scale = true;
  const CalibrationResult r = CalibrateFromLog(sim.imu, opt);
  ASSERT_TRUE(r.gyro_scale.has_value() && r.gyro_scale->ok) << r.gyro_scale->why_not;
  const Mat3& s_true = sim.true_calibration.gyr_scale;
  const double err = (r.calibration.gyr_scale - s_true).cwiseAbs().maxCoeff();
  const double err0 = (Mat3::Identity() - s_true).cwiseAbs().maxCoeff();
  std::printf("gyro scale: largest entry error %.5f (identity %.5f), %d rotations\n", err, err0,
              r.gyro_scale->rotations);
  EXPECT_LT(err, 0.2 * err0);
  EXPECT_LT(r.gyro_scale->rms_after_deg, r.gyro_scale->rms_before_deg);
}

/// 10 % of the samples magnetically disturbed: ten blocks, each 1 % of the log, with a constant
/// extra field of 0.3 F in a random direction (a magnet or iron near the sensor).
TEST(CalibrateTest, TenPercentDisturbedSamplesStayWithinTwiceTheThresholds) {
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    sim::SimOutput sim = sim::RunScenario(sim::Scenario::kCalibration, seed);
    eval::DisturbTenPercent(seed, &sim);
    const CalibrationResult r = CalibrateFromLog(sim.imu, {});
    ASSERT_TRUE(r.mag.has_value());
    const CalibrationErrors e = eval::CompareCalibration(r.calibration, sim);
    Print("disturbed", seed, e);
    ExpectWithin(e, 2.0);
    EXPECT_GT(r.mag->downweighted_fraction, 0.05);
  }
}

}  // namespace
}  // namespace mimu::calib
