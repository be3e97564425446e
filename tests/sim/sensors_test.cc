// Sensor models: noise statistics against theory, the correction undoes the distortion,
// parameters depend on the seed only.
#include "sim/sensors.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <vector>

#include "core/conventions.h"
#include "sim/scenarios.h"
#include "tests/sim/sim_test_helpers.h"

namespace mimu::sim {
namespace {

using testing::IdealParams;
using testing::IntegrateGyro;

constexpr int kSeeds = 50;

// Issue 3: "with noise, the drift grows like the theoretical random walk". With white rate
// noise of density N the integrated angle error per earth axis is a random walk with
// variance N²·t (the rotation of the sensor does not change this: Σ R_k n_k Δt has covariance
// N² t I for isotropic n). Over 50 seeds × 3 axes the sample variance / theory ratio has a
// standard deviation of √(2/150) ≈ 0.12; the band [0.6, 1.45] is about ±3.5σ.
TEST(SimSensorsTest, GyroNoiseDriftGrowsLikeRandomWalk) {
  const double kDurationS = 60.0;
  const std::vector<double> check_times = {15.0, 30.0, 60.0};
  std::vector<double> sum_sq(check_times.size(), 0.0);
  double density = 0.0;
  for (int seed = 0; seed < kSeeds; ++seed) {
    SimParams p = IdealParams("A");
    p.sensor.gyroscope.noise_density_dps_sqrt_hz = GyroParams().noise_density_dps_sqrt_hz;
    density = p.sensor.gyroscope.noise_density_dps_sqrt_hz * kDegToRad;
    const SimOutput out = RunScenario(Scenario::kA, 1000 + seed, p, kDurationS);
    const auto q = IntegrateGyro(out.imu, out.truth.q(0));
    for (size_t i = 0; i < check_times.size(); ++i) {
      const int k = static_cast<int>(std::llround(check_times[i] * p.rate_hz));
      const Vec3 err_earth = QuatLog(q[k] * out.truth.q(k).conjugate());
      sum_sq[i] += err_earth.squaredNorm();
    }
  }
  for (size_t i = 0; i < check_times.size(); ++i) {
    const double var = sum_sq[i] / (3.0 * kSeeds);
    const double theory = density * density * check_times[i];
    EXPECT_GT(var / theory, 0.6) << "t = " << check_times[i];
    EXPECT_LT(var / theory, 1.45) << "t = " << check_times[i];
  }
}

// The bias random walk: Var[β(T) − β(0)] = K² T per axis.
TEST(SimSensorsTest, GyroBiasRandomWalkHasItsDensity) {
  const double kDurationS = 100.0;
  double sum_sq = 0.0, k_rw = 0.0;
  for (int seed = 0; seed < kSeeds; ++seed) {
    SimParams p = IdealParams("C");
    p.sensor.gyroscope.bias_random_walk_dps_sqrt_s = 1e-3;
    k_rw = 1e-3 * kDegToRad;
    const SimOutput out = RunScenario(Scenario::kC, 2000 + seed, p, kDurationS);
    const MatX3& b = out.truth.gyr_bias;
    sum_sq += (b.row(b.rows() - 1) - b.row(0)).squaredNorm();
    // The gyro reads the bias (the sensor is static and otherwise ideal).
    EXPECT_LT((out.imu.gyr - b).cwiseAbs().maxCoeff(), 1e-15);
  }
  const double ratio = sum_sq / (3.0 * kSeeds) / (k_rw * k_rw * kDurationS);
  EXPECT_GT(ratio, 0.6);
  EXPECT_LT(ratio, 1.45);
}

// Issue 3: "the accelerometer at rest reads the truth-rotated gravity". After the true
// correction, the mean over each static hold equals R_ES^T [0, 0, g] within the noise of the
// mean (4σ/√n per axis).
TEST(SimSensorsTest, AccelerometerAtRestReadsRotatedGravity) {
  const SimOutput out = RunScenario(Scenario::kCalibration, 21);
  const ImuLog cal = out.true_calibration.Apply(out.imu);
  const double sigma =
      AccelParams().noise_density_ug_sqrt_hz * 1e-6 * kGravity * std::sqrt(out.params.rate_hz);
  const VecX& rest = *out.truth.extra.Find("rest");
  int holds = 0;
  for (int k = 0; k < out.imu.size();) {
    if (rest[k] == 0.0) {
      ++k;
      continue;
    }
    int end = k;
    while (end < out.imu.size() && rest[end] == 1.0) ++end;
    const int n = end - k;
    Vec3 mean_residual = Vec3::Zero();
    for (int i = k; i < end; ++i) {
      const Vec3 expected = out.truth.q(i).conjugate() * RestSpecificForceEnu();
      mean_residual += cal.acc.row(i).transpose() - expected;
    }
    mean_residual /= n;
    EXPECT_LT(mean_residual.cwiseAbs().maxCoeff(), 4.0 * sigma / std::sqrt(n) + 1e-12)
        << "hold starting at " << out.imu.t[k] << " s";
    // The raw reading is off by the bias and scale (the correction matters).
    ++holds;
    k = end;
  }
  EXPECT_EQ(holds, out.params.scenario.calibration.orientations + 1);
}

// Calibration::Apply(raw) with the true correction reproduces the ideal field: exactly without
// noise, within the noise otherwise; the raw readings are far from it (hard/soft iron).
TEST(SimSensorsTest, TrueCalibrationRecoversIdealField) {
  for (bool noise : {false, true}) {
    SimParams p = DefaultSimParams("calibration");
    if (!noise) {
      p.sensor.magnetometer.noise_density_ut_sqrt_hz = 0.0;
      p.sensor.gyroscope.noise_density_dps_sqrt_hz = 0.0;
      p.sensor.gyroscope.bias_random_walk_dps_sqrt_s = 0.0;
      p.sensor.accelerometer.noise_density_ug_sqrt_hz = 0.0;
    }
    const SimOutput out = RunScenario(Scenario::kCalibration, 8, p);
    const ImuLog cal = out.true_calibration.Apply(out.imu);
    const Trajectory& tr = out.truth;
    MatX3 h(tr.size(), 3);
    h << *tr.extra.Find("mag_true_x"), *tr.extra.Find("mag_true_y"), *tr.extra.Find("mag_true_z");
    const double rms_cal = std::sqrt((cal.mag - h).squaredNorm() / tr.size());
    const double rms_raw = std::sqrt((out.imu.mag - h).squaredNorm() / tr.size());
    const double sigma = MagParams().noise_density_ut_sqrt_hz * std::sqrt(p.rate_hz);
    if (noise) {
      // A = D⁻¹ scales the noise by ≈ 1 ± 5 %: RMS over 3 axes ≈ √3 σ.
      EXPECT_NEAR(rms_cal / (std::sqrt(3.0) * sigma), 1.0, 0.15);
      EXPECT_LT((cal.mag - h).colwise().mean().cwiseAbs().maxCoeff(), 0.02);
    } else {
      EXPECT_LT(rms_cal, 1e-9);
      // The gyro and accelerometer too: the ideal rate and specific force.
      EXPECT_LT((cal.gyr - out.motion.omega).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT((cal.acc - out.motion.specific_force).cwiseAbs().maxCoeff(), 1e-9);
    }
    EXPECT_GT(rms_raw, 1.0);  // 5 µT hard iron, 5 % soft iron
  }
}

// Issue 3: "a clean magnetometer has constant norm and dip". In test A (clean field, manual
// rotations) the calibrated norm stays at F and the dip at the configured value; the dip is
// also recovered without the true orientation, from the accelerometer during static holds.
TEST(SimSensorsTest, CleanMagnetometerHasConstantNormAndDip) {
  const SimOutput out = RunScenario(Scenario::kA, 4);
  const ImuLog cal = out.true_calibration.Apply(out.imu);
  const double F = out.params.field.magnitude_ut, dip = out.params.field.dip_deg;
  const double sigma = MagParams().noise_density_ut_sqrt_hz * std::sqrt(out.params.rate_hz);
  const auto stats = testing::ComputeFieldStats(cal.mag, out.truth, F);
  double max_norm_dev = 0.0, max_dip_dev = 0.0;
  for (size_t k = 0; k < stats.ratio.size(); ++k) {
    max_norm_dev = std::max(max_norm_dev, std::abs(stats.ratio[k] - 1.0) * F);
    max_dip_dev = std::max(max_dip_dev, std::abs(stats.dip_deg[k] - dip));
  }
  // 8001 samples: the largest of |N(0, σ²)| projections stays below ~5σ (+5 % scaling).
  EXPECT_LT(max_norm_dev, 5.5 * sigma);
  EXPECT_LT(max_dip_dev, 5.5 * sigma / F * kRadToDeg);
  // Accelerometer-based dip at rest: a·m = −g F sin(dip).
  // Per sample the noise is ≈ 0.26° (acc 0.11°, mag 0.23° at 100 Hz); the mean over the
  // ~3000 rest samples has ≈ 0.005°.
  const VecX& rest = *out.truth.extra.Find("rest");
  double sum = 0.0, max_dev = 0.0;
  int n = 0;
  for (int k = 0; k < out.imu.size(); ++k) {
    if (rest[k] == 0.0) continue;
    const Vec3 a = cal.acc.row(k).transpose(), m = cal.mag.row(k).transpose();
    const double dip_acc = -std::asin(a.dot(m) / (a.norm() * m.norm())) * kRadToDeg;
    sum += dip_acc;
    max_dev = std::max(max_dev, std::abs(dip_acc - dip));
    ++n;
  }
  ASSERT_GT(n, 1000);
  EXPECT_NEAR(sum / n, dip, 0.05);
  EXPECT_LT(max_dev, 1.5);
  // And the truth says so too: nothing disturbed.
  EXPECT_EQ(out.truth.extra.Find("mag_disturbed")->sum(), 0.0);
}

// Issue 3: "the sensor's parameters depend on the seed only, not on the scenario".
TEST(SimSensorsTest, SensorAndRigDependOnSeedOnly) {
  SimParams fast = DefaultSimParams("C");
  fast.rate_hz = 2000.0 / 7.0;
  const SimParams calibration = DefaultSimParams(Scenario::kCalibration);
  const SimOutput a = RunScenario(Scenario::kCalibration, 42, calibration, 20.0);
  const SimOutput c = RunScenario(Scenario::kC, 42, fast, 20.0);
  const SimOutput other = RunScenario(Scenario::kCalibration, 43, calibration, 20.0);
  for (const char* key : {"bias_rad_s", "scale", "sensitivity"}) {
    EXPECT_EQ(TruthJson(a)["gyroscope"][key], TruthJson(c)["gyroscope"][key]) << key;
  }
  EXPECT_EQ(TruthJson(a)["magnetometer"], TruthJson(c)["magnetometer"]);
  EXPECT_EQ(TruthJson(a)["accelerometer"]["bias"], TruthJson(c)["accelerometer"]["bias"]);
  EXPECT_EQ(TruthJson(a)["alignment"], TruthJson(c)["alignment"]);
  EXPECT_NE(TruthJson(a)["magnetometer"]["hard_iron"],
            TruthJson(other)["magnetometer"]["hard_iron"]);
  EXPECT_NE(TruthJson(a)["alignment"], TruthJson(other)["alignment"]);
  // Switching a noise source off does not change the drawn sensor.
  SimParams quiet = DefaultSimParams("calibration");
  quiet.sensor.gyroscope.noise_density_dps_sqrt_hz = 0.0;
  EXPECT_EQ(TruthJson(RunScenario(Scenario::kCalibration, 42, quiet, 20.0))["magnetometer"],
            TruthJson(a)["magnetometer"]);
}

// The drawn errors have the configured spreads (over many seeds).
TEST(SimSensorsTest, DrawnErrorsHaveConfiguredSpread) {
  const SensorParams p;
  double gyr = 0.0, hard = 0.0, rot = 0.0;
  constexpr int kN = 400;
  for (int s = 0; s < kN; ++s) {
    const SensorErrors e = DrawSensorErrors(p, s);
    gyr += e.gyr_bias.squaredNorm();
    hard += e.mag_hard_iron.squaredNorm();
    rot += QuatLog(e.q_mag_imu).squaredNorm();
    // D symmetric positive definite, so A = D⁻¹ is a proper soft-iron correction.
    EXPECT_LT((e.mag_distortion - e.mag_distortion.transpose()).norm(), 1e-15);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Mat3>(e.mag_distortion).eigenvalues().minCoeff(), 0.5);
  }
  // √(mean square per axis) vs the std; with 1200 draws the relative error is ≈ 2 %.
  EXPECT_NEAR(std::sqrt(gyr / (3 * kN)) / (p.gyroscope.bias_std_dps * kDegToRad), 1.0, 0.08);
  EXPECT_NEAR(std::sqrt(hard / (3 * kN)) / p.magnetometer.hard_iron_std_ut, 1.0, 0.08);
  EXPECT_NEAR(std::sqrt(rot / (3 * kN)) / (p.magnetometer.rotation_std_deg * kDegToRad), 1.0, 0.08);
}

}  // namespace
}  // namespace mimu::sim
