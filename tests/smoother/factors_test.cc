// The smoother's residuals (smoother/factors.h; this is the only test file that includes it, so
// its autodiff templates compile in one test translation unit):
//  - Jacobians (autodiff, and the hand-written ones of GyroFactor and VelocityFactor) against
//    Ceres' GradientChecker (Ridders' numeric differences) at seeded random points, quaternion
//    blocks on EigenQuaternionManifold; the hand-written ones also against autodiff of the same
//    residual, in the ambient coordinates;
//  - every residual vanishes at the true state of a consistent synthetic log, and has the
//    hand-derived value off it;
//  - HeadingOnlyJacobian removes exactly the earth-frame tilt directions.
#include "smoother/factors.h"

#include <ceres/gradient_checker.h>
#include <ceres/manifold.h>
#include <ceres/sized_cost_function.h>
#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "core/conventions.h"
#include "smoother/preintegration.h"
#include "tests/smoother/exact_log.h"

namespace mimu::smoother {
namespace {

using CostPtr = std::unique_ptr<ceres::CostFunction>;

using testing::ExactLog;
using testing::kDipRad;
using testing::kFieldUt;
using testing::kRateHz;
using testing::MakeExactLog;
const Vec3 kHardIron(4.0, -7.0, 2.5);
const Vec3 kGyrBias(0.02, -0.035, 0.01);
const Quat kStart = QuatFromEulerZyx(0.3, -0.5, 2.0);

/// Loose noise levels like the smoother's defaults: they only set the scale of the residuals.
PreintegrationNoise Noise() {
  PreintegrationNoise n;
  n.gyr_noise_density = 0.005;
  n.gyr_rate_error = 0.005;
  n.acc_noise_density = 0.05;
  return n;
}

/// A rotating sensor (rates up to ≈ 3 rad/s) with exact readings (tests/smoother/exact_log.h),
/// gyro bias kGyrBias and hard iron kHardIron.
ExactLog MakeRotatingLog(int n) {
  return MakeExactLog((n - 1) / kRateHz, kStart, kGyrBias,
                      [](double t) {
                        return Vec3(1.5 * std::sin(1.1 * t) + 0.4, 1.2 * std::cos(1.7 * t),
                                    -0.8 + 2.0 * std::sin(t));
                      },
                      kHardIron);
}

/// Seeded random test points.
class Random {
 public:
  explicit Random(uint64_t seed) : rng_(seed) {}
  double Uniform(double lo, double hi) { return std::uniform_real_distribution<>(lo, hi)(rng_); }
  Vec3 Vector(double scale) {
    return Vec3(Uniform(-scale, scale), Uniform(-scale, scale), Uniform(-scale, scale));
  }
  /// A rotation with a uniformly random axis and angle up to max_angle.
  Quat Rotation(double max_angle = kPi) {
    Vec3 axis = Vector(1.0);
    while (axis.norm() < 1e-3) axis = Vector(1.0);
    return QuatExp(axis.normalized() * Uniform(0.0, max_angle));
  }

 private:
  std::mt19937_64 rng_;
};

/// Ceres raw quaternion block: Eigen order [x, y, z, w] (the EigenQuaternionManifold's).
struct QuatBlock {
  double v[4];
  explicit QuatBlock(const Quat& q) {
    Eigen::Map<Quat> m(v);
    m = q.normalized();
  }
  Quat q() const { return Quat(v[3], v[0], v[1], v[2]); }
};

/// Checks the cost function's Jacobians against Ridders' differences in the tangent space.
/// GradientChecker's own verdict is relative per entry, which fails on structural zeros
/// (1e-16 against 1e-15); the comparison here is entrywise relative to the block's largest
/// entry, with Ridders' extrapolation good to ~1e-10 of it. Ridders' default first step (1e-2
/// of the parameter) is too coarse for the heading residual's curvature in the ambient
/// quaternion: its extrapolation returned entries off by up to 20 % (1.667 vs 2.012) where
/// plain central differences with step 1e-7 agree with autodiff to 1e-9. 1e-4 fixes that.
void ExpectJacobiansMatch(const ceres::CostFunction& cost,
                          const std::vector<const ceres::Manifold*>& manifolds,
                          const std::vector<const double*>& params, const char* what) {
  constexpr double kTolerance = 1e-8;
  ceres::NumericDiffOptions options;
  options.ridders_relative_initial_step_size = 1e-4;
  ceres::GradientChecker checker(&cost, &manifolds, options);
  ceres::GradientChecker::ProbeResults results;
  checker.Probe(params.data(), kTolerance, &results);
  ASSERT_TRUE(results.return_value) << what;
  ASSERT_EQ(results.local_jacobians.size(), params.size());
  for (size_t b = 0; b < params.size(); ++b) {
    const ceres::Matrix& J = results.local_jacobians[b];
    const ceres::Matrix& N = results.local_numeric_jacobians[b];
    ASSERT_EQ(J.rows(), N.rows());
    ASSERT_EQ(J.cols(), N.cols());
    const double scale = std::max(1e-3, N.cwiseAbs().maxCoeff());
    EXPECT_LT((J - N).cwiseAbs().maxCoeff(), kTolerance * scale)
        << what << ", block " << b << "\nautodiff\n"
        << J << "\nnumeric\n"
        << N;
  }
}

/// Evaluates residuals only.
Eigen::VectorXd Residual(const ceres::CostFunction& cost, const std::vector<const double*>& p) {
  Eigen::VectorXd r(cost.num_residuals());
  EXPECT_TRUE(cost.Evaluate(p.data(), r.data(), nullptr));
  return r;
}

constexpr int kRandomPoints = 20;
constexpr uint64_t kSeed = 20180076;  // any fixed seed: the points are reproducible

class SmootherFactorJacobianTest : public ::testing::Test {
 protected:
  SmootherFactorJacobianTest() : rlog_(MakeRotatingLog(60)) {
    interval_ = Preintegrate(rlog_.log, 5, 48, kGyrBias, Noise());
  }
  ExactLog rlog_;
  KnotInterval interval_;
  ceres::EigenQuaternionManifold quat_;
  Random rnd_{kSeed};
};

TEST_F(SmootherFactorJacobianTest, GyroFactor) {
  const CostPtr cost(GyroFactor::Create(interval_));
  ASSERT_EQ(cost->parameter_block_sizes(), (std::vector<int32_t>{4, 4, 3}));
  for (int i = 0; i < kRandomPoints; ++i) {
    const Quat qi = rnd_.Rotation();
    // Near the measurement (the factor's working range: SmallLog needs w > 0), 0.3 rad off.
    const QuatBlock bi(qi), bj(qi * interval_.dR * rnd_.Rotation(0.3));
    const Vec3 b = kGyrBias + rnd_.Vector(0.05);
    ExpectJacobiansMatch(*cost, {&quat_, &quat_, nullptr}, {bi.v, bj.v, b.data()}, "gyro");
  }
}

TEST_F(SmootherFactorJacobianTest, GyroScaleFactor) {
  const CostPtr cost(GyroScaleFactor::Create(interval_));
  ASSERT_EQ(cost->parameter_block_sizes(), (std::vector<int32_t>{4, 4, 3, 9}));
  for (int i = 0; i < kRandomPoints; ++i) {
    const Quat qi = rnd_.Rotation();
    const QuatBlock bi(qi), bj(qi * interval_.dR * rnd_.Rotation(0.3));
    const Vec3 b = kGyrBias + rnd_.Vector(0.05);
    Eigen::Matrix<double, 9, 1> s;
    for (int e = 0; e < 9; ++e) s[e] = rnd_.Uniform(-0.01, 0.01);
    ExpectJacobiansMatch(*cost, {&quat_, &quat_, nullptr, nullptr},
                         {bi.v, bj.v, b.data(), s.data()}, "gyro scale");
  }
}

TEST_F(SmootherFactorJacobianTest, VelocityFactor) {
  const CostPtr cost(VelocityFactor::Create(interval_));
  for (int i = 0; i < kRandomPoints; ++i) {
    const QuatBlock q(rnd_.Rotation());
    const Vec3 vi = rnd_.Vector(2.0), vj = rnd_.Vector(2.0), ba = rnd_.Vector(0.2);
    ExpectJacobiansMatch(*cost, {&quat_, nullptr, nullptr, nullptr},
                         {q.v, vi.data(), vj.data(), ba.data()}, "velocity");
  }
}

TEST_F(SmootherFactorJacobianTest, MagFullFactor) {
  const CostPtr cost(MagFullFactor::Create(interval_, 1.0 / (0.3 * kFieldUt)));
  for (int i = 0; i < kRandomPoints; ++i) {
    const QuatBlock q(rnd_.Rotation());
    const double f[2] = {kFieldUt * rnd_.Uniform(0.8, 1.2), rnd_.Uniform(-1.4, 1.4)};
    const Vec3 hi = kHardIron + rnd_.Vector(5.0);
    ExpectJacobiansMatch(*cost, {&quat_, nullptr, nullptr}, {q.v, f, hi.data()}, "mag full");
  }
}

TEST_F(SmootherFactorJacobianTest, MagHeadingFactor) {
  const CostPtr cost(MagHeadingFactor::Create(interval_, 1.0 / (0.3 * kFieldUt)));
  for (int i = 0; i < kRandomPoints; ++i) {
    const QuatBlock q(rnd_.Rotation());
    const Vec3 hi = kHardIron + rnd_.Vector(5.0);
    ExpectJacobiansMatch(*cost, {&quat_, nullptr}, {q.v, hi.data()}, "mag heading");
  }
}

TEST_F(SmootherFactorJacobianTest, MagNormFactor) {
  const CostPtr cost(MagNormFactor::Create(interval_, 1.0 / (0.3 * kFieldUt)));
  for (int i = 0; i < kRandomPoints; ++i) {
    const double f[2] = {kFieldUt * rnd_.Uniform(0.8, 1.2), rnd_.Uniform(-1.4, 1.4)};
    const Vec3 hi = kHardIron + rnd_.Vector(20.0);
    ExpectJacobiansMatch(*cost, {nullptr, nullptr}, {f, hi.data()}, "mag norm");
  }
}

TEST_F(SmootherFactorJacobianTest, RestFactor) {
  const CostPtr cost(RestFactor::Create(1.0 / 2e-4));
  for (int i = 0; i < kRandomPoints; ++i) {
    const Quat qi = rnd_.Rotation();
    const QuatBlock bi(qi), bj(qi * rnd_.Rotation(0.3));
    ExpectJacobiansMatch(*cost, {&quat_, &quat_}, {bi.v, bj.v}, "rest");
  }
}

TEST_F(SmootherFactorJacobianTest, PriorsAndGauge) {
  const CostPtr walk(RandomWalkFactor::Create(50.0));
  const CostPtr prior(Vec3Prior::Create(Vec3(0.1, -0.2, 0.3), 20.0));
  const CostPtr vprior(VelocityPrior::Create(3.0));
  const CostPtr gauge(HeadingGauge::Create(kStart, 1e3));
  for (int i = 0; i < kRandomPoints; ++i) {
    const Vec3 a = rnd_.Vector(1.0), b = rnd_.Vector(1.0);
    ExpectJacobiansMatch(*walk, {nullptr, nullptr}, {a.data(), b.data()}, "random walk");
    ExpectJacobiansMatch(*prior, {nullptr}, {a.data()}, "vec3 prior");
    ExpectJacobiansMatch(*vprior, {nullptr}, {a.data()}, "velocity prior");
    const QuatBlock q(rnd_.Rotation(0.5) * kStart);
    ExpectJacobiansMatch(*gauge, {&quat_}, {q.v}, "heading gauge");
  }
}

/// r = x0 · x1 with the Jacobian of x0 + x1: what a wrong derivation looks like.
class WrongJacobian : public ceres::SizedCostFunction<1, 2> {
 public:
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    r[0] = p[0][0] * p[0][1];
    if (J != nullptr && J[0] != nullptr) J[0][0] = J[0][1] = 1.0;
    return true;
  }
};

void CheckWrongJacobian() {
  static const WrongJacobian cost;
  static const double x[2] = {2.0, 3.0};
  ExpectJacobiansMatch(cost, {nullptr}, {x}, "wrong");
}

TEST(SmootherFactorCheckerTest, CatchesAWrongJacobian) {
  EXPECT_NONFATAL_FAILURE(CheckWrongJacobian(), "wrong, block 0");
}

// --- Hand-written Jacobians against autodiff of the same residual ---

/// Residuals and ambient Jacobians (every block, quaternions in their 4 coordinates) of two
/// cost functions agree: residuals to 1e-12 and Jacobians to 1e-9, relative to the largest entry
/// (of the residual, of each block).
void ExpectSameEvaluation(const ceres::CostFunction& a, const ceres::CostFunction& b,
                          const std::vector<const double*>& params, const char* what) {
  ASSERT_EQ(a.parameter_block_sizes(), b.parameter_block_sizes());
  ASSERT_EQ(a.num_residuals(), b.num_residuals());
  const int nr = a.num_residuals();
  const std::vector<int32_t>& sizes = a.parameter_block_sizes();
  std::vector<Eigen::VectorXd> ja(sizes.size()), jb(sizes.size());
  std::vector<double*> pa, pb;
  for (size_t k = 0; k < sizes.size(); ++k) {
    ja[k].setZero(nr * sizes[k]);
    jb[k].setConstant(nr * sizes[k], 1.0);  // no entry may be left unwritten
    pa.push_back(ja[k].data());
    pb.push_back(jb[k].data());
  }
  Eigen::VectorXd ra(nr), rb(nr);
  ASSERT_TRUE(a.Evaluate(params.data(), ra.data(), pa.data())) << what;
  ASSERT_TRUE(b.Evaluate(params.data(), rb.data(), pb.data())) << what;
  // Same code on doubles, but Eigen vectorises the double quaternion products and not the
  // Jet ones: the residuals agree to rounding only.
  EXPECT_LT((ra - rb).cwiseAbs().maxCoeff(), 1e-12 * std::max(1.0, ra.cwiseAbs().maxCoeff()))
      << what << "\n"
      << ra << "\n"
      << rb;
  for (size_t k = 0; k < sizes.size(); ++k) {
    const double scale = std::max(1e-3, ja[k].cwiseAbs().maxCoeff());
    EXPECT_LT((ja[k] - jb[k]).cwiseAbs().maxCoeff(), 1e-9 * scale)
        << what << ", block " << k << "\nautodiff " << ja[k].transpose() << "\nanalytic "
        << jb[k].transpose();
  }
}

TEST_F(SmootherFactorJacobianTest, GyroAnalyticMatchesAutoDiff) {
  const CostPtr autodiff(GyroFactor::CreateAutoDiff(interval_));
  const CostPtr analytic(GyroFactor::Create(interval_));
  ASSERT_NE(dynamic_cast<const GyroFactorAnalytic*>(analytic.get()), nullptr);
  for (int i = 0; i < kRandomPoints; ++i) {
    const Quat qi = rnd_.Rotation();
    QuatBlock bi(qi), bj(qi * interval_.dR * rnd_.Rotation(0.3));
    // Also off the unit sphere (the derivatives are of the ambient formula) and past w < 0.
    if (i % 4 == 1) bi.v[0] += 0.05;
    if (i % 4 == 2) bj.v[2] -= 0.05;
    if (i % 4 == 3)
      for (double& c : bj.v) c = -c;
    const Vec3 b = kGyrBias + rnd_.Vector(0.05);
    ExpectSameEvaluation(*autodiff, *analytic, {bi.v, bj.v, b.data()}, "gyro");
  }
}

TEST_F(SmootherFactorJacobianTest, VelocityAnalyticMatchesAutoDiff) {
  const CostPtr autodiff(VelocityFactor::CreateAutoDiff(interval_));
  const CostPtr analytic(VelocityFactor::Create(interval_));
  ASSERT_NE(dynamic_cast<const VelocityFactorAnalytic*>(analytic.get()), nullptr);
  for (int i = 0; i < kRandomPoints; ++i) {
    QuatBlock q(rnd_.Rotation());
    if (i % 2 == 1) q.v[1] *= 1.1;  // off the unit sphere
    const Vec3 vi = rnd_.Vector(2.0), vj = rnd_.Vector(2.0), ba = rnd_.Vector(0.2);
    ExpectSameEvaluation(*autodiff, *analytic, {q.v, vi.data(), vj.data(), ba.data()}, "velocity");
  }
}

TEST_F(SmootherFactorJacobianTest, AnalyticFactorsAcceptPartialJacobianRequests) {
  const CostPtr gyro(GyroFactor::Create(interval_));
  const CostPtr vel(VelocityFactor::Create(interval_));
  const QuatBlock qi(rnd_.Rotation()), qj(rnd_.Rotation());
  const Vec3 b = kGyrBias, v = rnd_.Vector(1.0), ba = Vec3::Zero();
  double r[3], j4[12], j3[9];
  const double* gp[] = {qi.v, qj.v, b.data()};
  double* gj[] = {nullptr, j4, nullptr};
  EXPECT_TRUE(gyro->Evaluate(gp, r, gj));
  const double* vp[] = {qi.v, v.data(), v.data(), ba.data()};
  double* vj[] = {nullptr, nullptr, j3, nullptr};
  EXPECT_TRUE(vel->Evaluate(vp, r, vj));
  EXPECT_TRUE(gyro->Evaluate(gp, r, nullptr));
  EXPECT_TRUE(vel->Evaluate(vp, r, nullptr));
}

// --- Residuals at and near the true state ---

TEST(SmootherFactorResidualTest, GyroZeroAtTruthAndFirstOrderInTheBias) {
  const ExactLog r = MakeRotatingLog(60);
  const int s0 = 5, s1 = 48;
  const QuatBlock qi(r.q[s0]), qj(r.q[s1]);
  {
    const KnotInterval k = Preintegrate(r.log, s0, s1, kGyrBias, Noise());
    const CostPtr cost(GyroFactor::Create(k));
    EXPECT_LT(Residual(*cost, {qi.v, qj.v, kGyrBias.data()}).norm() * k.rot_sigma, 1e-12);
    // Off the truth by a rotation θ about the sensor axis at knot j: |r| = θ/σ (to θ²/24).
    const Vec3 theta(0.01, -0.02, 0.005);
    const QuatBlock qj_off(r.q[s1] * QuatExp(theta));
    const Eigen::VectorXd res = Residual(*cost, {qi.v, qj_off.v, kGyrBias.data()});
    EXPECT_LT((res * k.rot_sigma - theta).norm(), 1e-3 * theta.norm());
  }
  // Linearised at a bias δ away from the truth, the factor at the true bias b corrects ΔR by
  // Exp(J_b (b − b̄)): what is left is second order, against |J_b δ| uncorrected.
  const Vec3 delta(0.02, -0.015, 0.01);
  const KnotInterval k = Preintegrate(r.log, s0, s1, kGyrBias + delta, Noise());
  const CostPtr cost(GyroFactor::Create(k));
  const Vec3 b_lin = kGyrBias + delta;
  const double uncorrected = Residual(*cost, {qi.v, qj.v, b_lin.data()}).norm() * k.rot_sigma;
  const double corrected = Residual(*cost, {qi.v, qj.v, kGyrBias.data()}).norm() * k.rot_sigma;
  EXPECT_NEAR(uncorrected, (k.J_bias * delta).norm(), 0.05 * uncorrected);
  // What remains is second order in δ Δt (and the J_r truncation, ~1e-4 of |J δ|): measured
  // 5.7e-4 · |J δ|; bound at 1 %.
  EXPECT_LT(corrected, 0.01 * uncorrected) << "uncorrected " << uncorrected;
}

TEST(SmootherFactorResidualTest, VelocityZeroForConstantAccelerationAndAccelerometerBias) {
  // A non-rotating sensor at kStart accelerating at a_E, with an accelerometer bias b_a:
  // acc = R^T (a_E − g_E) + b_a. Then v_j = v_i + a_E Δt and, with b_a as the bias block,
  // R^T (v_j − v_i − g_E Δt) = Δv + J_ba b_a holds exactly.
  const int n = 40;
  const Vec3 a_E(0.7, -1.2, 0.4), b_a(0.05, -0.03, 0.08), v_i(0.3, 0.1, -0.2);
  ImuLog log;
  log.t = VecX::LinSpaced(n, 0.0, (n - 1) / kRateHz);
  log.gyr = kGyrBias.transpose().replicate(n, 1);
  log.acc = (kStart.conjugate() * (a_E - GravityEnu()) + b_a).transpose().replicate(n, 1);
  const KnotInterval k = Preintegrate(log, 2, 30, kGyrBias, Noise());
  const CostPtr cost(VelocityFactor::Create(k));
  const QuatBlock q(kStart);
  const Vec3 v_j = v_i + a_E * k.dt;
  EXPECT_LT(Residual(*cost, {q.v, v_i.data(), v_j.data(), b_a.data()}).norm() * k.dv_sigma, 1e-12);
  // Without the bias block the residual is the bias' velocity error b_a Δt, in units of σ.
  const Vec3 zero = Vec3::Zero();
  EXPECT_NEAR(Residual(*cost, {q.v, v_i.data(), v_j.data(), zero.data()}).norm() * k.dv_sigma,
              b_a.norm() * k.dt, 1e-12);
}

TEST(SmootherFactorResidualTest, MagnetometerFactorsZeroAtTruthWithHardIron) {
  const ExactLog r = MakeRotatingLog(60);
  const int s0 = 5, s1 = 48;
  const KnotInterval k = Preintegrate(r.log, s0, s1, kGyrBias, Noise());
  const double info = 1.0 / (0.3 * kFieldUt);
  const QuatBlock q(r.q[s0]);
  const double f[2] = {kFieldUt, kDipRad};
  const CostPtr full(MagFullFactor::Create(k, info));
  const CostPtr heading(MagHeadingFactor::Create(k, info));
  const CostPtr norm(MagNormFactor::Create(k, info));
  EXPECT_LT(Residual(*full, {q.v, f, kHardIron.data()}).norm(), 1e-10);
  EXPECT_LT(Residual(*heading, {q.v, kHardIron.data()}).norm(), 1e-10);
  EXPECT_LT(Residual(*norm, {f, kHardIron.data()}).norm(), 1e-10);
  // Without the hard iron none of them is zero (the data carries a 8.4 µT offset).
  const Vec3 zero = Vec3::Zero();
  EXPECT_GT(Residual(*full, {q.v, f, zero.data()}).norm(), 0.05);
  EXPECT_GT(Residual(*norm, {f, zero.data()}).norm(), 1e-3);
}

TEST(SmootherFactorResidualTest, MagHeadingIsMinusSineOfTheEarthFrameHeadingError) {
  // An estimate rotated by ψ about the earth vertical from the truth sees m_E = Rz(ψ) h_E =
  // [−F_h sin ψ, F_h cos ψ, ·]: r = info · m_E,x / |m_E,xy| = −info · sin ψ. An earth-x tilt
  // leaves m_E,x = 0 (h_E lies in the y-z plane), an earth-y tilt β does not (−F_v sin β).
  const ExactLog r = MakeRotatingLog(60);
  const KnotInterval k = Preintegrate(r.log, 5, 48, kGyrBias, Noise());
  const double info = 3.0;
  const CostPtr heading(MagHeadingFactor::Create(k, info));
  for (const double psi : {0.3, -1.0, 2.5}) {
    const QuatBlock q(QuatFromYaw(psi) * r.q[5]);
    EXPECT_NEAR(Residual(*heading, {q.v, kHardIron.data()})[0], -info * std::sin(psi), 1e-10);
  }
  const QuatBlock tilt_x(Quat(Eigen::AngleAxisd(0.4, Vec3::UnitX())) * r.q[5]);
  EXPECT_NEAR(Residual(*heading, {tilt_x.v, kHardIron.data()})[0], 0.0, 1e-10);
  const QuatBlock tilt_y(Quat(Eigen::AngleAxisd(0.4, Vec3::UnitY())) * r.q[5]);
  EXPECT_GT(std::abs(Residual(*heading, {tilt_y.v, kHardIron.data()})[0]), 0.5);
}

// q and −q are the same rotation: every residual that takes a knot orientation must give the
// same value for either sign, also with relative rotations near π (where SmallLog's sign
// choice switches), so that a knot whose initial value or Ceres step crosses the w = 0
// hemisphere boundary is not penalised.
TEST(SmootherFactorResidualTest, SignFlippedOrientationsGiveTheSameResiduals) {
  const ExactLog r = MakeRotatingLog(60);
  const int s0 = 5, s1 = 48;
  const KnotInterval k = Preintegrate(r.log, s0, s1, kGyrBias, Noise());
  auto flipped = [](const Quat& q) { return Quat(-q.w(), -q.x(), -q.y(), -q.z()); };
  const QuatBlock qi(r.q[s0]), qj(r.q[s1]), qi_neg(flipped(r.q[s0])), qj_neg(flipped(r.q[s1]));
  // Off the truth, so that the residuals are not all zero.
  const Quat off = r.q[s1] * QuatExp(Vec3(0.02, -0.01, 0.03));
  const QuatBlock qo(off), qo_neg(flipped(off));
  const CostPtr gyro(GyroFactor::Create(k));
  const Eigen::VectorXd g = Residual(*gyro, {qi.v, qo.v, kGyrBias.data()});
  EXPECT_GT(g.norm(), 1.0);
  for (const auto& [a, b] : {std::make_pair(&qi_neg, &qo), std::make_pair(&qi, &qo_neg),
                             std::make_pair(&qi_neg, &qo_neg)}) {
    EXPECT_LT((Residual(*gyro, {a->v, b->v, kGyrBias.data()}) - g).norm(), 1e-9 * g.norm());
  }
  const double info = 1.0 / (0.3 * kFieldUt);
  const double f[2] = {kFieldUt, kDipRad};
  const CostPtr full(MagFullFactor::Create(k, info));
  const CostPtr heading(MagHeadingFactor::Create(k, info));
  const QuatBlock yawed(QuatFromYaw(0.4) * r.q[s0]), yawed_neg(flipped(QuatFromYaw(0.4) * r.q[s0]));
  EXPECT_LT((Residual(*full, {yawed_neg.v, f, kHardIron.data()}) -
             Residual(*full, {yawed.v, f, kHardIron.data()}))
                .norm(),
            1e-12);
  EXPECT_NEAR(Residual(*heading, {yawed_neg.v, kHardIron.data()})[0],
              Residual(*heading, {yawed.v, kHardIron.data()})[0], 1e-12);
  // Rest between knots 179.9° apart about a fixed axis, either sign: the residual's size is the
  // angle the other way round (SmallLog is 2·sin(θ/2)·axis for the shorter arc).
  const CostPtr rest(RestFactor::Create(1.0));
  const Quat a = QuatFromEulerZyx(0.2, 0.4, -1.1);
  const Quat b = a * Quat(Eigen::AngleAxisd(179.9 * kDegToRad, Vec3(1, 2, -1).normalized()));
  const QuatBlock ba(a), bb(b), bb_neg(flipped(b));
  const Eigen::VectorXd rp = Residual(*rest, {ba.v, bb.v});
  EXPECT_NEAR(rp.norm(), 2.0 * std::sin(0.5 * 179.9 * kDegToRad), 1e-9);
  EXPECT_LT((Residual(*rest, {ba.v, bb_neg.v}) - rp).norm(), 1e-12);
}

TEST(SmootherFactorResidualTest, RestIsTheRelativeRotation) {
  const CostPtr cost(RestFactor::Create(100.0));
  const Quat qi = QuatFromEulerZyx(0.2, 0.4, -1.1);
  const QuatBlock bi(qi);
  EXPECT_LT(Residual(*cost, {bi.v, bi.v}).norm(), 1e-14);
  const Vec3 theta(0.003, -0.001, 0.002);
  const QuatBlock bj(qi * QuatExp(theta));
  // r = Log(R_i^T R_j) / σ = θ / σ (SmallLog: relative error θ²/24 ≈ 6e-7 here).
  EXPECT_LT((Residual(*cost, {bi.v, bj.v}) - 100.0 * theta).norm(), 1e-6 * 100.0 * theta.norm());
}

TEST(SmootherFactorResidualTest, HeadingGaugeMeasuresEarthVerticalRotation) {
  const CostPtr gauge(HeadingGauge::Create(kStart, 1e3));
  const QuatBlock at(kStart);
  EXPECT_LT(std::abs(Residual(*gauge, {at.v})[0]), 1e-12);
  // q = Rz(ψ) q̄: Log(q q̄*) = ψ e_z, residual 1e3 · 2 sin(ψ/2) (SmallLog).
  const double psi = 0.01;
  const QuatBlock yawed(QuatFromYaw(psi) * kStart);
  EXPECT_NEAR(Residual(*gauge, {yawed.v})[0], 1e3 * 2.0 * std::sin(psi / 2), 1e-9);
  // A tilt about the earth x axis changes no heading.
  const QuatBlock tilted(Quat(Eigen::AngleAxisd(0.01, Vec3::UnitX())) * kStart);
  EXPECT_LT(std::abs(Residual(*gauge, {tilted.v})[0]), 1e-9);
}

// --- HeadingOnlyJacobian ---

TEST(SmootherHeadingOnlyJacobianTest, TangentJacobianIsHeadingOnly) {
  const ExactLog r = MakeRotatingLog(60);
  const KnotInterval k = Preintegrate(r.log, 5, 48, kGyrBias, Noise());
  const double info = 1.0 / (0.3 * kFieldUt);
  const CostPtr inner(MagHeadingFactor::Create(k, info));
  const HeadingOnlyJacobian wrapped(MagHeadingFactor::Create(k, info));
  ASSERT_EQ(wrapped.num_residuals(), 1);
  ASSERT_EQ(wrapped.parameter_block_sizes(), inner->parameter_block_sizes());
  ceres::EigenQuaternionManifold manifold;
  Random rnd(kSeed + 1);
  for (int i = 0; i < kRandomPoints; ++i) {
    // Tilted by up to 0.5 rad and 1 rad off in heading from the truth, so the inner factor
    // does depend on the tilt.
    const Quat q_eval = QuatFromYaw(rnd.Uniform(-1.0, 1.0)) * rnd.Rotation(0.5) * r.q[5];
    const QuatBlock q(q_eval);
    const Vec3 hi = kHardIron + rnd.Vector(2.0);
    const double* params[] = {q.v, hi.data()};
    double r_wrapped, r_inner;
    Eigen::Matrix<double, 1, 4> Jq_wrapped, Jq_inner;
    Eigen::Matrix<double, 1, 3> Jh_wrapped, Jh_inner;
    double* jac_wrapped[] = {Jq_wrapped.data(), Jh_wrapped.data()};
    double* jac_inner[] = {Jq_inner.data(), Jh_inner.data()};
    ASSERT_TRUE(wrapped.Evaluate(params, &r_wrapped, jac_wrapped));
    ASSERT_TRUE(inner->Evaluate(params, &r_inner, jac_inner));
    EXPECT_EQ(r_wrapped, r_inner);
    EXPECT_EQ(Jh_wrapped, Jh_inner);  // the hard-iron block passes through

    Eigen::Matrix<double, 4, 3, Eigen::RowMajor> P;
    ASSERT_TRUE(manifold.PlusJacobian(q.v, P.data()));
    const Eigen::RowVector3d Jt = Jq_wrapped * P;
    const Eigen::RowVector3d Jt_inner = Jq_inner * P;
    // Tangent columns 0, 1 (earth-frame x/y rotations): zero; the inner factor's are not.
    EXPECT_NEAR(Jt[0], 0.0, 1e-12);
    EXPECT_NEAR(Jt[1], 0.0, 1e-12);
    EXPECT_GT(Jt_inner.head<2>().norm(), 1e-3) << "point " << i << ": tilt-insensitive";

    // Column 2 is the numeric derivative under q ← Plus(q, ε e_z) = [sin ε e_z, cos ε] ⊗ q, an
    // earth-frame rotation by 2ε about the vertical (left multiplication).
    constexpr double kEps = 1e-6;
    double q_plus[4], q_minus[4];
    const double d_plus[3] = {0.0, 0.0, kEps}, d_minus[3] = {0.0, 0.0, -kEps};
    ASSERT_TRUE(manifold.Plus(q.v, d_plus, q_plus));
    ASSERT_TRUE(manifold.Plus(q.v, d_minus, q_minus));
    EXPECT_LT(AngleBetween(Quat(q_plus[3], q_plus[0], q_plus[1], q_plus[2]),
                           QuatFromYaw(2.0 * kEps) * q_eval),
              1e-12);
    double r_plus, r_minus;
    const double* p_plus[] = {q_plus, hi.data()};
    const double* p_minus[] = {q_minus, hi.data()};
    ASSERT_TRUE(inner->Evaluate(p_plus, &r_plus, nullptr));
    ASSERT_TRUE(inner->Evaluate(p_minus, &r_minus, nullptr));
    const double numeric = (r_plus - r_minus) / (2.0 * kEps);
    EXPECT_NEAR(Jt[2], numeric, 1e-7 * std::max(1.0, std::abs(numeric)));
    EXPECT_NEAR(Jt[2], Jt_inner[2], 1e-12);
  }
}

TEST(SmootherHeadingOnlyJacobianTest, ResidualOnlyAndPartialJacobianRequests) {
  const ExactLog r = MakeRotatingLog(60);
  const KnotInterval k = Preintegrate(r.log, 5, 48, kGyrBias, Noise());
  const HeadingOnlyJacobian wrapped(MagHeadingFactor::Create(k, 1.0));
  const CostPtr inner(MagHeadingFactor::Create(k, 1.0));
  const QuatBlock q(QuatFromYaw(0.2) * r.q[5]);
  const double* params[] = {q.v, kHardIron.data()};
  double r_w, r_i;
  ASSERT_TRUE(wrapped.Evaluate(params, &r_w, nullptr));
  ASSERT_TRUE(inner->Evaluate(params, &r_i, nullptr));
  EXPECT_EQ(r_w, r_i);
  // Ceres passes nullptr for constant blocks (here the quaternion): the rest still comes out.
  Eigen::Matrix<double, 1, 3> Jh_w, Jh_i;
  double* jw[] = {nullptr, Jh_w.data()};
  double* ji[] = {nullptr, Jh_i.data()};
  ASSERT_TRUE(wrapped.Evaluate(params, &r_w, jw));
  ASSERT_TRUE(inner->Evaluate(params, &r_i, ji));
  EXPECT_EQ(Jh_w, Jh_i);
}

}  // namespace
}  // namespace mimu::smoother
