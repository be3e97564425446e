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
#include "sim/scenarios.h"

namespace mimu::calib {
namespace {

/// Errors of an estimated calibration against the simulator's truth. The soft iron's scale is
/// not observable (mag_ellipsoid.h): the truth is compared after the same normalisation,
/// trace(A) = 3, which scales the true field magnitude by 3 / trace(A_true).
struct Errors {
  double hard_iron_rel = 0.0;  ///< |b − b_true| / F_true
  double soft_iron_rel = 0.0;  ///< ‖A − A_true,n‖_F / ‖A_true,n‖_F
  double field_rel = 0.0;      ///< |F − F_true,n| / F_true,n
  double rotation_deg = 0.0;   ///< angle of q_imu_mag against the truth
  double dip_deg = 0.0;        ///< |dip − dip_true|
  double gyro_bias_dps = 0.0;  ///< |b_g − b_g,true|, °/s
  /// Calibrated field direction against the truly calibrated one (the calibration's error),
  /// rms over the clean samples.
  double direction_rms_deg = 0.0;
  /// ... against the true local field (truth.csv mag_true_*): sensor noise included, whose
  /// floor (0.2 µT per axis on 50 µT: ≈ 0.32°) is what the true calibration itself scores
  /// (direction_floor_deg).
  double direction_vs_field_deg = 0.0;
  double direction_floor_deg = 0.0;
  double norm_spread = 0.0;  ///< std/mean of the calibrated norm, clean samples
};

Errors Compare(const Calibration& est, const sim::SimOutput& sim) {
  const Calibration& tru = sim.true_calibration;
  Errors e;
  const double s = 3.0 / tru.mag_soft_iron.trace();
  const Mat3 a_true = s * tru.mag_soft_iron;
  const double f_true = tru.field_magnitude;
  e.hard_iron_rel = (est.mag_hard_iron - tru.mag_hard_iron).norm() / f_true;
  e.soft_iron_rel = (est.mag_soft_iron - a_true).norm() / a_true.norm();
  e.field_rel = std::abs(est.field_magnitude - s * f_true) / (s * f_true);
  e.rotation_deg = AngleBetween(est.q_imu_mag, tru.q_imu_mag) * kRadToDeg;
  e.dip_deg = std::abs(est.dip_deg - tru.dip_deg);
  e.gyro_bias_dps = (est.gyr_bias - tru.gyr_bias).norm() * kRadToDeg;
  const ImuLog cal = est.Apply(sim.imu);
  const ImuLog ideal = tru.Apply(sim.imu);
  const VecX& hx = *sim.truth.extra.Find("mag_true_x");
  const VecX& hy = *sim.truth.extra.Find("mag_true_y");
  const VecX& hz = *sim.truth.extra.Find("mag_true_z");
  const VecX& disturbed = *sim.truth.extra.Find("mag_disturbed");
  const auto angle = [](const Vec3& a, const Vec3& b) {
    return std::atan2(a.cross(b).norm(), a.dot(b));
  };
  double ss = 0.0, ss_field = 0.0, ss_floor = 0.0, sum = 0.0, sum2 = 0.0;
  int n = 0;
  for (int i = 0; i < cal.size(); ++i) {
    if (disturbed[i] > 0.5) continue;
    const Vec3 m = cal.mag.row(i).transpose();
    const Vec3 h(hx[i], hy[i], hz[i]);
    const Vec3 m_ideal = ideal.mag.row(i).transpose();
    ss += std::pow(angle(m, m_ideal), 2);
    ss_field += std::pow(angle(m, h), 2);
    ss_floor += std::pow(angle(m_ideal, h), 2);
    sum += m.norm();
    sum2 += m.squaredNorm();
    ++n;
  }
  e.direction_rms_deg = std::sqrt(ss / n) * kRadToDeg;
  e.direction_vs_field_deg = std::sqrt(ss_field / n) * kRadToDeg;
  e.direction_floor_deg = std::sqrt(ss_floor / n) * kRadToDeg;
  const double mean = sum / n;
  e.norm_spread = std::sqrt(std::max(0.0, sum2 / n - mean * mean)) / mean;
  return e;
}

void Print(const char* what, uint64_t seed, const Errors& e) {
  std::printf(
      "%s seed %llu: hard iron %.4f %% of F, soft iron %.4f %%, F %.4f %%, rotation %.4f deg, "
      "dip %.4f deg, gyro bias %.5f deg/s, direction rms %.4f deg (vs true field %.4f, true "
      "calibration %.4f), norm spread "
      "%.4f %%\n",
      what, static_cast<unsigned long long>(seed), 100 * e.hard_iron_rel, 100 * e.soft_iron_rel,
      100 * e.field_rel, e.rotation_deg, e.dip_deg, e.gyro_bias_dps, e.direction_rms_deg,
      e.direction_vs_field_deg, e.direction_floor_deg, 100 * e.norm_spread);
}

/// Issue 13's thresholds, times `factor` (2 with disturbed samples).
void ExpectWithin(const Errors& e, double factor) {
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
    const Errors e = Compare(r.calibration, sim);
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
    std::mt19937 rng(static_cast<uint32_t>(seed));
    std::normal_distribution<double> g(0.0, 1.0);
    const int n = sim.imu.size();
    const int block = n / 100;
    VecX& flag = *const_cast<VecX*>(sim.truth.extra.Find("mag_disturbed"));
    for (int k = 0; k < 10; ++k) {
      const Vec3 d =
          0.3 * sim.true_calibration.field_magnitude * Vec3(g(rng), g(rng), g(rng)).normalized();
      const int first = (2 * k + 1) * n / 20 - block / 2;
      for (int i = first; i < first + block; ++i) {
        sim.imu.mag.row(i) += d.transpose();
        flag[i] = 1.0;
      }
    }
    const CalibrationResult r = CalibrateFromLog(sim.imu, {});
    ASSERT_TRUE(r.mag.has_value());
    const Errors e = Compare(r.calibration, sim);
    Print("disturbed", seed, e);
    ExpectWithin(e, 2.0);
    EXPECT_GT(r.mag->downweighted_fraction, 0.05);
  }
}

}  // namespace
}  // namespace mimu::calib
