// Sphere fit of magnetometer readings (calib/mag_sphere.h) on hand-made readings with a known
// centre (hard iron) and radius (field magnitude), and the hard-iron fit with known
// orientations on readings m = Rᵀ h_E + b made from known h_E and b.
#include "calib/mag_sphere.h"

#include <gtest/gtest.h>

#include <random>

#include "core/conventions.h"
#include "core/error.h"

namespace mimu::calib {
namespace {

const Vec3 kCenter(6.0, -9.0, 4.5);
constexpr double kRadius = 48.0;

/// n readings of the field in random orientations (directions uniform on the sphere), with
/// white noise of `noise` per axis.
std::vector<Vec3> Readings(int n, double noise, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Vec3> pts;
  for (int i = 0; i < n; ++i) {
    const Vec3 u = Vec3(g(rng), g(rng), g(rng)).normalized();
    pts.push_back(kCenter + kRadius * u + noise * Vec3(g(rng), g(rng), g(rng)));
  }
  return pts;
}

TEST(SphereFitTest, ExactReadingsGiveTheCentreAndRadius) {
  const SphereFit f = FitSphere(Readings(200, 0.0, 1));
  ASSERT_TRUE(f.ok);
  EXPECT_EQ(f.finite, 200);
  // |m| spans 48 ± 11.9 (the centre's norm): few readings lie within 5 % of the median.
  EXPECT_LT(f.kept_at_zero, 100);
  EXPECT_NEAR((f.center - kCenter).norm(), 0.0, 1e-9);
  EXPECT_NEAR(f.radius, kRadius, 1e-9);
  EXPECT_NEAR(f.rms_residual, 0.0, 1e-9);
  EXPECT_EQ(f.kept, 200);
  EXPECT_GT(f.coverage, 0.25);  // uniform coverage: 1/3
}

TEST(SphereFitTest, NoisyReadings) {
  // 0.5 µT per axis (a MEMS magnetometer's noise): the centre of 2000 readings is known to
  // about 0.5 / sqrt(2000 / 3) ≈ 0.02 µT per axis.
  const SphereFit f = FitSphere(Readings(2000, 0.5, 2));
  ASSERT_TRUE(f.ok);
  EXPECT_LT((f.center - kCenter).norm(), 0.15);
  EXPECT_NEAR(f.radius, kRadius, 0.1);
  EXPECT_NEAR(f.rms_residual, 0.5, 0.1);
}

TEST(SphereFitTest, DisturbedReadingsAreTrimmed) {
  std::vector<Vec3> pts = Readings(1000, 0.2, 3);
  // A quarter of the readings inside a disturbance: 30 % stronger field.
  for (int i = 0; i < 250; ++i) pts[i] = kCenter + 1.3 * (pts[i] - kCenter);
  const SphereFit f = FitSphere(pts);
  ASSERT_TRUE(f.ok);
  EXPECT_LT((f.center - kCenter).norm(), 0.1);
  EXPECT_NEAR(f.radius, kRadius, 0.1);
  EXPECT_EQ(f.kept, 750);
}

TEST(SphereFitTest, MostlyDisturbedReadingsAreRefused) {
  // 60 % of the readings in a field 20–60 % stronger and varying (a field gradient, as at
  // P2 of test E): what remains on the sphere is too little to trust.
  std::vector<Vec3> pts = Readings(1000, 0.2, 6);
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> scale(1.2, 1.6);
  for (int i = 0; i < 600; ++i) pts[i] = kCenter + scale(rng) * (pts[i] - kCenter);
  const SphereFit f = FitSphere(pts);
  EXPECT_FALSE(f.ok);
  // Refused for the kept fraction, not for coverage or size: the same fit passes when the
  // fraction is not required.
  EXPECT_LT(f.kept, 500);
  SphereFitParams lenient;
  lenient.min_kept_fraction = 0.0;
  EXPECT_TRUE(FitSphere(pts, lenient).ok);
}

TEST(SphereFitTest, KeptAtZeroCountsTheZeroCentredSphere) {
  // Readings of a calibrated sensor (centre 0): the zero-centred sphere holds all of them.
  std::vector<Vec3> pts = Readings(300, 0.0, 8);
  for (Vec3& q : pts) q -= kCenter;
  const SphereFit f = FitSphere(pts);
  ASSERT_TRUE(f.ok);
  EXPECT_EQ(f.kept_at_zero, 300);
  EXPECT_LT(f.center.norm(), 1e-9);
}

TEST(SphereFitTest, OneRotationAxisIsNotEnough) {
  // Rotation about z only: the readings lie on a circle, and the centre is free along z.
  std::vector<Vec3> pts;
  for (int i = 0; i < 200; ++i) {
    const double a = 2.0 * kPi * i / 200.0;
    pts.push_back(kCenter + kRadius * Vec3(0.6 * std::cos(a), 0.6 * std::sin(a), -0.8));
  }
  EXPECT_FALSE(FitSphere(pts).ok);
  // With noise the algebraic fit is no longer singular; the coverage test must refuse it.
  std::mt19937 rng(9);
  std::normal_distribution<double> g(0.0, 0.05);
  for (Vec3& q : pts) q += Vec3(g(rng), g(rng), g(rng));
  const SphereFit f = FitSphere(pts);
  EXPECT_FALSE(f.ok);
  EXPECT_LT(f.coverage, 0.01);
}

TEST(SphereFitTest, DirectionCoverageOfHandCases) {
  // The six axis directions: covariance I/3.
  const std::vector<Vec3> axes = {Vec3::UnitX(),  -Vec3::UnitX(), Vec3::UnitY(),
                                  -Vec3::UnitY(), Vec3::UnitZ(),  -Vec3::UnitZ()};
  EXPECT_NEAR(DirectionCoverage(axes), 1.0 / 3.0, 1e-12);
  // A cone about z (one rotation axis): no variance along z, however wide the cone.
  std::vector<Vec3> cone;
  for (int i = 0; i < 36; ++i) {
    const double a = 2.0 * kPi * i / 36.0;
    cone.push_back(Vec3(0.8 * std::cos(a), 0.8 * std::sin(a), 0.6));
  }
  EXPECT_NEAR(DirectionCoverage(cone), 0.0, 1e-12);
  EXPECT_EQ(DirectionCoverage({Vec3::UnitX()}), 0.0);
  EXPECT_EQ(DirectionCoverage({}), 0.0);
}

TEST(SphereFitTest, TooFewOrNonFiniteReadings) {
  EXPECT_FALSE(FitSphere({}).ok);
  EXPECT_FALSE(FitSphere(Readings(10, 0.0, 4)).ok);  // below min_points
  std::vector<Vec3> pts = Readings(100, 0.0, 5);
  pts[3] = Vec3::Constant(std::nan(""));
  const SphereFit f = FitSphere(pts);
  ASSERT_TRUE(f.ok);
  EXPECT_EQ(f.kept, 99);
  EXPECT_NEAR((f.center - kCenter).norm(), 0.0, 1e-9);
}

const Vec3 kFieldEarth(0.0, 16.0, -41.0);  // about BROAD's lab field, µT (ENU, dip 69°)

/// n random orientations (uniform quaternions) and the readings m = Rᵀ h_E + kCenter of each,
/// with white noise of `noise` per axis.
void OrientedReadings(int n, double noise, uint32_t seed, std::vector<Quat>* q,
                      std::vector<Vec3>* m) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int i = 0; i < n; ++i) {
    const Quat qi = Quat(g(rng), g(rng), g(rng), g(rng)).normalized();
    q->push_back(qi);
    m->push_back(QuatToMatrix(qi).transpose() * kFieldEarth + kCenter +
                 noise * Vec3(g(rng), g(rng), g(rng)));
  }
}

TEST(OrientedHardIronTest, ExactReadingsGiveTheOffsetAndTheEarthField) {
  std::vector<Quat> q;
  std::vector<Vec3> m;
  OrientedReadings(50, 0.0, 6, &q, &m);
  const OrientedHardIronFit f = FitHardIronWithOrientation(q, m);
  ASSERT_TRUE(f.ok);
  EXPECT_EQ(f.used, 50);
  EXPECT_NEAR((f.hard_iron - kCenter).norm(), 0.0, 1e-9);
  EXPECT_NEAR((f.field_earth - kFieldEarth).norm(), 0.0, 1e-9);
  EXPECT_NEAR(f.rms_residual, 0.0, 1e-9);
}

TEST(OrientedHardIronTest, NoisyReadingsAndNonFinitePairs) {
  std::vector<Quat> q;
  std::vector<Vec3> m;
  OrientedReadings(2000, 0.5, 7, &q, &m);
  m[10] = Vec3::Constant(std::nan(""));
  q[20].coeffs().setConstant(std::nan(""));
  const OrientedHardIronFit f = FitHardIronWithOrientation(q, m);
  ASSERT_TRUE(f.ok);
  EXPECT_EQ(f.used, 1998);
  // Standard error about 0.5 / sqrt(1998 / 2) per axis = 0.016 µT: 0.1 is six of them.
  EXPECT_LT((f.hard_iron - kCenter).norm(), 0.1);
  EXPECT_LT((f.field_earth - kFieldEarth).norm(), 0.1);
  EXPECT_NEAR(f.rms_residual, 0.5 * std::sqrt(3.0), 0.05);
}

TEST(OrientedHardIronTest, NoFitWhenTheOrientationsCannotSeparateTheOffset) {
  // One orientation: any b' = b + d with h' = h − R d fits as well.
  std::vector<Quat> q(40, QuatFromEulerZyx(0.3, -0.2, 1.0));
  std::vector<Vec3> m;
  for (const Quat& qi : q) m.push_back(QuatToMatrix(qi).transpose() * kFieldEarth + kCenter);
  EXPECT_FALSE(FitHardIronWithOrientation(q, m).ok);
  // Rotation about the vertical only: b_z and h_z stay mixed.
  q.clear();
  m.clear();
  for (int i = 0; i < 40; ++i) {
    q.push_back(QuatFromYaw(2.0 * kPi * i / 40.0));
    m.push_back(QuatToMatrix(q.back()).transpose() * kFieldEarth + kCenter);
  }
  EXPECT_FALSE(FitHardIronWithOrientation(q, m).ok);
  // Fewer than 10 pairs.
  q.resize(9);
  m.resize(9);
  EXPECT_FALSE(FitHardIronWithOrientation(q, m).ok);
}

TEST(OrientedHardIronTest, ConditioningOfTurnsAboutThreeAxes) {
  // Turns of ±φ about x, y and z: the mean rotation is (1 − 2c/3) I with c = 1 − cos φ, so
  // the normal matrix N [[I, M], [Mᵀ, I]] has eigenvalues N (1 ± (1 − 2c/3)) and conditioning
  // c / (3 − c) (hand-derived).
  for (double phi_deg : {2.0, 4.0, 6.0, 20.0}) {
    std::vector<Quat> q;
    std::vector<Vec3> m;
    for (int rep = 0; rep < 2; ++rep) {
      for (int axis = 0; axis < 3; ++axis) {
        for (double sign : {1.0, -1.0}) {
          q.push_back(QuatExp(sign * phi_deg * kDegToRad * Vec3::Unit(axis)));
          m.push_back(QuatToMatrix(q.back()).transpose() * kFieldEarth + kCenter);
        }
      }
    }
    const double c = 1.0 - std::cos(phi_deg * kDegToRad);
    const OrientedHardIronFit f = FitHardIronWithOrientation(q, m);
    EXPECT_NEAR(f.conditioning, c / (3.0 - c), 1e-9) << phi_deg;
    EXPECT_EQ(f.ok, c / (3.0 - c) >= kMinOrientedConditioning) << phi_deg;  // 2°, 4° no; 6° yes
    if (f.ok) {
      EXPECT_NEAR((f.hard_iron - kCenter).norm(), 0.0, 1e-6) << phi_deg;
    }
  }
}

TEST(OrientedHardIronTest, StandardErrorMatchesTheScatterOverSeeds) {
  // 20 independent noisy fits: the spread of b about the truth agrees with the reported
  // standard error (per axis, pooled: ratio within 0.7–1.4 for 60 samples of a chi statistic).
  double se2 = 0.0, err2 = 0.0;
  for (uint32_t seed = 10; seed < 30; ++seed) {
    std::vector<Quat> q;
    std::vector<Vec3> m;
    OrientedReadings(200, 0.5, seed, &q, &m);
    const OrientedHardIronFit f = FitHardIronWithOrientation(q, m);
    ASSERT_TRUE(f.ok);
    se2 += f.hard_iron_std.squaredNorm();
    err2 += (f.hard_iron - kCenter).squaredNorm();
  }
  const double ratio = std::sqrt(err2 / se2);  // measured when written: 0.90
  EXPECT_GT(ratio, 0.7);
  EXPECT_LT(ratio, 1.4);
}

TEST(OrientedHardIronTest, NonUnitOrientationIsAnError) {
  std::vector<Quat> q;
  std::vector<Vec3> m;
  OrientedReadings(20, 0.0, 8, &q, &m);
  q[5].coeffs().setZero();
  EXPECT_THROW(FitHardIronWithOrientation(q, m), Error);
}

TEST(OrientedHardIronTest, SizeMismatchIsAnError) {
  std::vector<Quat> q(12, Quat::Identity());
  std::vector<Vec3> m(11, kFieldEarth);
  EXPECT_THROW(FitHardIronWithOrientation(q, m), Error);
}

}  // namespace
}  // namespace mimu::calib
