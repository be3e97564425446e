// Ellipsoid fit types on hand-made readings m = D u F + b with directions u uniform on the
// sphere (no inertial data), the Li & Griffiths start alone, and the gyro bias on a hand-made
// rest log with a known bias.
#include "calib/mag_ellipsoid.h"

#include <gtest/gtest.h>

#include <random>

#include "calib/gyro_bias.h"
#include "core/conventions.h"
#include "core/error.h"

namespace mimu::calib {
namespace {

const Vec3 kB(5.0, -7.0, 3.0);
constexpr double kF = 50.0;

/// A log of n readings D (F u) + b + noise, gyro tumbling (two axes) so that the one-axis check
/// passes, accelerometer constant.
ImuLog Readings(const Mat3& D, int n, double noise, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  ImuLog log;
  log.t.resize(n);
  log.gyr.resize(n, 3);
  log.acc.resize(n, 3);
  log.mag.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    const Vec3 u = Vec3(g(rng), g(rng), g(rng)).normalized();
    log.t[i] = 0.01 * i;
    log.gyr.row(i) << std::sin(0.1 * i), std::cos(0.1 * i), 0.5;
    log.acc.row(i) << 0.0, 0.0, kGravity;
    log.mag.row(i) = (D * (kF * u) + kB + noise * Vec3(g(rng), g(rng), g(rng))).transpose();
  }
  return log;
}

/// A = D⁻¹ scaled to trace 3 (the fit's normalisation), and F scaled alike.
Mat3 NormalisedA(const Mat3& D) {
  const Mat3 A = D.inverse();
  return 3.0 * A / A.trace();
}

TEST(MagEllipsoidTest, LiGriffithsStartIsExactOnAnEllipsoid) {
  Mat3 D;
  D << 1.1, 0.05, -0.02, 0.05, 0.95, 0.03, -0.02, 0.03, 1.02;
  const ImuLog log = Readings(D, 500, 0.0, 1);
  std::vector<Vec3> pts;
  for (int i = 0; i < log.size(); ++i) pts.push_back(log.mag.row(i));
  Vec3 b;
  Mat3 A;
  double F = 0.0;
  ASSERT_TRUE(FitEllipsoidAlgebraic(pts, &b, &A, &F));
  EXPECT_LT((b - kB).norm(), 1e-8);
  EXPECT_LT((A - NormalisedA(D)).norm(), 1e-9);
  EXPECT_NEAR(F, kF * 3.0 / D.inverse().trace(), 1e-8);
}

TEST(MagEllipsoidTest, EachFitTypeRecoversItsModel) {
  struct Case {
    MagFitType type;
    Mat3 D;
  };
  Mat3 sym;
  sym << 1.08, 0.04, -0.03, 0.04, 0.93, 0.02, -0.03, 0.02, 1.01;
  const std::vector<Case> cases = {{MagFitType::kIdentity, Mat3::Identity()},
                                   {MagFitType::kDiagonal, Vec3(1.1, 0.92, 1.03).asDiagonal()},
                                   {MagFitType::kSymmetric, sym}};
  for (const Case& c : cases) {
    SCOPED_TRACE(MagFitTypeName(c.type));
    // 0.2 µT per axis (MEMS noise) on 3000 readings.
    const MagFit f = FitMagnetometer(Readings(c.D, 3000, 0.2, 2), c.type);
    EXPECT_EQ(f.type, c.type);
    EXPECT_LT((f.hard_iron - kB).norm(), 0.05);
    EXPECT_LT((f.soft_iron - NormalisedA(c.D)).norm(), 2e-3);
    EXPECT_LT(f.norm_spread_after, 0.005);
    // Standard errors of the right order: the 0.2 µT noise over ~1000 readings per axis.
    EXPECT_GT(f.hard_iron_std.minCoeff(), 1e-3);
    EXPECT_LT(f.hard_iron_std.maxCoeff(), 0.05);
    EXPECT_NEAR(f.coverage, 1.0 / 3.0, 0.03);
  }
}

TEST(MagEllipsoidTest, StrongSoftIronOnAWellCoveredLogIsFitted) {
  // Axis ratios 1.6 and 3.1 (condition numbers below max_condition = 5), directions uniform on
  // the sphere. The coverage pre-check once looked only at the readings the trimmed sphere fit
  // keeps, a band near the mean radius, and refused these (coverage 0.110 and 0.018).
  const Mat3 R = QuatToMatrix(QuatFromEulerZyx(0.3, -0.2, 0.7));
  for (const Vec3& axes : {Vec3(1.3, 1.0, 0.8125), Vec3(2.0, 1.0, 0.65)}) {
    SCOPED_TRACE(axes.transpose());
    const Mat3 D = R * axes.asDiagonal() * R.transpose();
    const MagFit f = FitMagnetometer(Readings(D, 3000, 0.2, 5), MagFitType::kSymmetric);
    EXPECT_EQ(f.type, MagFitType::kSymmetric);
    EXPECT_LT((f.hard_iron - kB).norm(), 0.1);
    EXPECT_LT((f.soft_iron - NormalisedA(D)).norm() / NormalisedA(D).norm(), 5e-3);
    EXPECT_LT(f.norm_spread_after, 0.005);
    EXPECT_GT(f.coverage, 0.2);  // of the calibrated directions: close to uniform's 1/3
  }
}

TEST(MagEllipsoidTest, AutoPicksSymmetricWithoutStillSamplesAndRobustLossIgnoresOutliers) {
  Mat3 sym;
  sym << 1.08, 0.04, -0.03, 0.04, 0.93, 0.02, -0.03, 0.02, 1.01;
  ImuLog log = Readings(sym, 3000, 0.2, 3);
  // The gyro reads > 20°/s everywhere, so nothing is still: "full" is not possible.
  for (int i = 0; i < 300; ++i) log.mag.row(i) += Vec3(12.0, 0.0, 0.0).transpose();
  const MagFit f = FitMagnetometer(log, MagFitType::kAuto);
  EXPECT_EQ(f.type, MagFitType::kSymmetric);
  EXPECT_LT((f.hard_iron - kB).norm(), 0.1);
  EXPECT_LT((f.soft_iron - NormalisedA(sym)).norm(), 4e-3);
  EXPECT_GT(f.downweighted_fraction, 0.08);
}

TEST(MagEllipsoidTest, KnownUpDirectionsDetermineTheRotationWithoutStillSamples) {
  // Random orientations q_i of a sensor in a field of magnitude kF and dip 60°, the gyro fast
  // everywhere (no still samples): "full" is refused from the accelerometer, but with the up
  // direction of every sample given (as a smoother's tilt gives it), R_imu_mag and the dip
  // come out. Raw readings m = D R_imu_magᵀ h_S + b, so the fit must return A = D⁻¹
  // (normalised) and R_imu_mag.
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  Mat3 D;
  D << 1.05, 0.02, -0.01, 0.02, 0.96, 0.03, -0.01, 0.03, 1.0;
  const Quat q_imu_mag(Eigen::AngleAxisd(3.0 * kDegToRad, Vec3(0.3, -0.5, 0.8).normalized()));
  const double dip = 60.0 * kDegToRad;
  const Vec3 h_E(0.0, kF * std::cos(dip), -kF * std::sin(dip));
  const int n = 3000;
  ImuLog log = Readings(D, n, 0.0, 5);  // for t and gyro; readings replaced below
  std::vector<Vec3> up(n);
  for (int i = 0; i < n; ++i) {
    const Quat q = Quat(g(rng), g(rng), g(rng), g(rng)).normalized();
    const Vec3 h_S = q.conjugate() * h_E;
    up[i] = q.conjugate() * Vec3::UnitZ();
    log.acc.row(i) = (kGravity * up[i]).transpose();
    const Vec3 noise = 0.2 * Vec3(g(rng), g(rng), g(rng));
    log.mag.row(i) = (D * (q_imu_mag.conjugate() * h_S) + kB + noise).transpose();
  }
  EXPECT_THROW(FitMagnetometer(log, MagFitType::kFull), Error);
  const MagFit f = FitMagnetometerWithUp(log, up, MagFitType::kFull);
  EXPECT_EQ(f.type, MagFitType::kFull);
  EXPECT_LT((f.hard_iron - kB).norm(), 0.05);
  EXPECT_LT((f.soft_iron - NormalisedA(D)).norm(), 2e-3);
  EXPECT_LT(f.q_imu_mag.angularDistance(q_imu_mag) * kRadToDeg, 0.05);
  EXPECT_NEAR(f.dip_deg, 60.0, 0.05);
  // One up direction per sample, or an error.
  up.pop_back();
  EXPECT_THROW(FitMagnetometerWithUp(log, up, MagFitType::kFull), Error);
}

TEST(MagEllipsoidTest, NoMagnetometerIsRefused) {
  ImuLog log = Readings(Mat3::Identity(), 300, 0.0, 4);
  log.mag.resize(0, 3);
  try {
    FitMagnetometer(log, MagFitType::kAuto);
    FAIL() << "no refusal";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("the log has no magnetometer"), std::string::npos);
  }
}

TEST(GyroBiasTest, RestIntervalsGiveTheBiasAndItsStandardError) {
  // 10 s rest, 5 s rotation at 1 rad/s, 10 s rest; bias (0.01, −0.02, 0.005) rad/s plus white
  // noise 0.002 rad/s.
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 0.002);
  const Vec3 bias(0.01, -0.02, 0.005);
  ImuLog log;
  const int n = 2500;
  log.t.resize(n);
  log.gyr.resize(n, 3);
  log.acc.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    log.t[i] = 0.01 * i;
    const bool moving = i >= 1000 && i < 1500;
    log.gyr.row(i) =
        (bias + Vec3(g(rng), g(rng), g(rng)) + (moving ? Vec3(0, 0, 1.0) : Vec3::Zero()))
            .transpose();
    log.acc.row(i) << 0.0, 0.0, kGravity;
  }
  const GyroBiasEstimate est = EstimateGyroBias(log);
  ASSERT_EQ(est.intervals.size(), 2u);
  // 2 × (1000 − 2·30 trimmed) samples: 0.002 / √1880 ≈ 4.6e-5 rad/s per axis.
  EXPECT_NEAR(est.std_error.x(), 0.002 / std::sqrt(1880.0), 1e-5);
  EXPECT_LT((est.bias - bias).cwiseAbs().maxCoeff(), 4.0 * est.std_error.maxCoeff());
  EXPECT_LT(est.drift_rad_s2.norm(), 1e-4);
}

}  // namespace
}  // namespace mimu::calib
