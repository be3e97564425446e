// Preintegration between two knots (smoother/preintegration.h) on hand-built logs whose exact
// answers follow from the sequence convention of core/conventions.h: gyro sample k acts over
// (t_{k-1}, t_k], q_k = q_{k-1} ⊗ Exp(ω_k Δt_k), and the accelerometer and magnetometer samples
// k are read at t_k, in the orientation q_k.
#include "smoother/preintegration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "core/conventions.h"

namespace mimu::smoother {
namespace {

constexpr double kRateHz = 100.0;
/// Timestamp jitter, fraction of the nominal interval: the integration must use each
/// sample's own Δt_k, not the mean.
constexpr double kJitter = 0.2;

/// A rotating-sensor log and the exact orientation sequence it integrates to.
struct RotatingLog {
  ImuLog log;
  std::vector<Quat> q;  ///< q_k after gyro sample k (q_0 = the start orientation)
};

/// Rates that change from sample to sample (so an off-by-one sample sum differs), peaking at
/// ≈ 4 rad/s (|ω| Δt ≤ 0.05 rad per sample), gyro reading = ω + gyr_bias, accelerometer =
/// R_k^T [0, 0, g] (no linear acceleration), magnetometer = R_k^T h_E + hard_iron.
RotatingLog MakeRotatingLog(int n, const Quat& q0, const Vec3& gyr_bias, const Vec3& h_E,
                            const Vec3& hard_iron, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jitter(-kJitter, kJitter);
  RotatingLog r;
  r.log.t.resize(n);
  r.log.gyr.resize(n, 3);
  r.log.acc.resize(n, 3);
  r.log.mag.resize(n, 3);
  r.q.resize(n);
  double t = 0.0;
  for (int k = 0; k < n; ++k) {
    if (k > 0) t += (1.0 + jitter(rng)) / kRateHz;
    r.log.t[k] = t;
    const Vec3 w(2.0 * std::sin(1.3 * t) + 0.5, 1.5 * std::cos(2.1 * t),
                 -1.0 + 2.5 * std::sin(0.7 * t + 1.0));
    r.q[k] = k == 0 ? q0 : IntegrateGyroStep(r.q[k - 1], w, t - r.log.t[k - 1]);
    r.log.gyr.row(k) = (w + gyr_bias).transpose();
    r.log.acc.row(k) = (r.q[k].conjugate() * RestSpecificForceEnu()).transpose();
    r.log.mag.row(k) = (r.q[k].conjugate() * h_E + hard_iron).transpose();
  }
  return r;
}

const Quat kStart = QuatFromEulerZyx(0.3, -0.5, 2.0);
const Vec3 kBias(0.02, -0.035, 0.01);
/// A field of 50 µT with 60° dip: h_E = F [0, cos dip, −sin dip] (ENU, north along +y).
const Vec3 kFieldEnu(0.0, 50.0 * std::cos(60.0 * kDegToRad), -50.0 * std::sin(60.0 * kDegToRad));
const Vec3 kHardIron(4.0, -7.0, 2.5);

TEST(SmootherPreintegrationTest, DeltaRIsTheProductOfGyroStepsAfterTheFirstKnot) {
  const RotatingLog r = MakeRotatingLog(60, kStart, kBias, kFieldEnu, kHardIron, 1);
  const int s0 = 7, s1 = 31;
  for (const Vec3& bias_lin : {kBias, Vec3(Vec3::Zero()), Vec3(0.1, 0.2, -0.3)}) {
    const KnotInterval k = Preintegrate(r.log, s0, s1, bias_lin, {});
    Quat expected = Quat::Identity();
    for (int s = s0 + 1; s <= s1; ++s) {
      expected = IntegrateGyroStep(expected, r.log.gyr.row(s).transpose() - bias_lin,
                                   r.log.t[s] - r.log.t[s - 1]);
    }
    EXPECT_LT(AngleBetween(k.dR, expected), 1e-12) << bias_lin.transpose();
    EXPECT_EQ(k.s0, s0);
    EXPECT_EQ(k.s1, s1);
    EXPECT_DOUBLE_EQ(k.dt, r.log.t[s1] - r.log.t[s0]);
    EXPECT_EQ(k.bias_lin, bias_lin);
  }
  // At the true bias, ΔR is the relative orientation R_{s0}^T R_{s1} of the truth...
  const KnotInterval k = Preintegrate(r.log, s0, s1, kBias, {});
  EXPECT_LT(AngleBetween(k.dR, r.q[s0].conjugate() * r.q[s1]), 1e-12);
  // ...and one sample off the convention (samples s0 .. s1−1) is far from it: the rates change
  // by ~0.03 rad/s per sample here, so the check above can tell the two apart.
  Quat off_by_one = Quat::Identity();
  for (int s = s0; s < s1; ++s) {
    off_by_one = IntegrateGyroStep(off_by_one, r.log.gyr.row(s).transpose() - kBias,
                                   r.log.t[s + 1] - r.log.t[s]);
  }
  EXPECT_GT(AngleBetween(k.dR, off_by_one), 1e-3);
}

TEST(SmootherPreintegrationTest, BiasJacobianMatchesCentralDifference) {
  const RotatingLog r = MakeRotatingLog(60, kStart, kBias, kFieldEnu, kHardIron, 2);
  const int s0 = 10, s1 = 45;  // 0.35 s, about 1 rad of rotation
  const Vec3 b_lin(0.01, 0.02, -0.01);
  const KnotInterval k = Preintegrate(r.log, s0, s1, b_lin, {});
  // Numeric J: ∂/∂δ Log(ΔR(b̄)^T ΔR(b̄ + δ)) at δ = 0 (Forster et al. 2017, Eq. 44).
  constexpr double kStep = 1e-6;
  Mat3 J_num;
  for (int j = 0; j < 3; ++j) {
    const Vec3 d = kStep * Vec3::Unit(j);
    const Quat plus = Preintegrate(r.log, s0, s1, b_lin + d, {}).dR;
    const Quat minus = Preintegrate(r.log, s0, s1, b_lin - d, {}).dR;
    J_num.col(j) =
        (QuatLog(k.dR.conjugate() * plus) - QuatLog(k.dR.conjugate() * minus)) / (2.0 * kStep);
  }
  // The recursion approximates the right Jacobian J_r(φ) ≈ I − ½[φ]x per sample: the dropped
  // term is [φ]x²/6, relative size |φ|²/6 ≤ 0.05²/6 ≈ 4e-4 at ≤ 4 rad/s and 100 Hz. ‖J‖ ≈ Δt.
  const double tol = 1e-3 * k.dt;
  EXPECT_LT((k.J_bias - J_num).cwiseAbs().maxCoeff(), tol) << "J\n"
                                                           << k.J_bias << "\nnumeric\n"
                                                           << J_num;
  // The rotation matters: J is far from the no-rotation value −Δt·I, so the check is not
  // passed by ignoring the Exp(φ_k)^T transport.
  EXPECT_GT((k.J_bias + k.dt * Mat3::Identity()).cwiseAbs().maxCoeff(), 20.0 * tol);
}

TEST(SmootherPreintegrationTest, ScaleJacobianMatchesCentralDifference) {
  // The corrected rate with a scale/misalignment error S is ω + S ω (ω = gyro − b̄, S row-major
  // in 9 entries): preintegrating a log whose gyro reads b̄ + (I + S) ω at b̄ gives ΔR(b̄, S),
  // and J_scale is ∂/∂s Log(ΔR(b̄)^T ΔR(b̄, S)) at S = 0.
  const RotatingLog r = MakeRotatingLog(60, kStart, kBias, kFieldEnu, kHardIron, 4);
  const int s0 = 10, s1 = 45;
  const KnotInterval k = Preintegrate(r.log, s0, s1, kBias, {});
  auto scaled_dR = [&](const Eigen::Matrix<double, 9, 1>& s) {
    Mat3 S;
    S << s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], s[8];
    ImuLog log = r.log;
    for (int i = 0; i < log.size(); ++i) {
      const Vec3 w = r.log.gyr.row(i).transpose() - kBias;
      log.gyr.row(i) = (kBias + (Mat3::Identity() + S) * w).transpose();
    }
    return Preintegrate(log, s0, s1, kBias, {}).dR;
  };
  constexpr double kStep = 1e-6;
  Eigen::Matrix<double, 3, 9> J_num;
  for (int e = 0; e < 9; ++e) {
    const Eigen::Matrix<double, 9, 1> d = kStep * Eigen::Matrix<double, 9, 1>::Unit(e);
    J_num.col(e) =
        (QuatLog(k.dR.conjugate() * scaled_dR(d)) - QuatLog(k.dR.conjugate() * scaled_dR(-d))) /
        (2.0 * kStep);
  }
  // ‖J_scale‖ ≈ |ω| Δt ≈ 1 rad here; same first-order J_r approximation as for the bias.
  const double scale = J_num.cwiseAbs().maxCoeff();
  ASSERT_GT(scale, 0.1);
  EXPECT_LT((k.J_scale - J_num).cwiseAbs().maxCoeff(), 1e-3 * scale) << "J_scale\n"
                                                                     << k.J_scale << "\nnumeric\n"
                                                                     << J_num;
}

TEST(SmootherPreintegrationTest, VelocityIncrementOfAStaticSensorIsTheSpecificForce) {
  const int n = 30;
  ImuLog log;
  log.t = VecX::LinSpaced(n, 0.0, (n - 1) / kRateHz);
  log.gyr = kBias.transpose().replicate(n, 1);  // only the bias: the sensor does not rotate
  const Vec3 f = kStart.conjugate() * RestSpecificForceEnu();  // R^T [0, 0, g]
  log.acc = f.transpose().replicate(n, 1);
  const int s0 = 3, s1 = 25;
  const KnotInterval k = Preintegrate(log, s0, s1, kBias, {});
  const double dt = log.t[s1] - log.t[s0];
  EXPECT_LT((k.dv - f * dt).norm(), 1e-12 * kGravity * dt) << k.dv.transpose();
  EXPECT_LT((k.J_dv_acc_bias + dt * Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT(AngleBetween(k.dR, Quat::Identity()), 1e-14);
  EXPECT_FALSE(log.has_mag());
  EXPECT_EQ(k.mag_mean, Vec3::Zero());
}

TEST(SmootherPreintegrationTest, NoiseSigmasFollowTheDensities) {
  // Hand derivation from the header: rot_sigma² = Σ (σ_g² Δt_k + (ε |ω_k| Δt_k)²),
  // dv_sigma² = Σ σ_a² Δt_k. With a constant rate |ω| = 2 rad/s and uniform Δt: closed form.
  const int n = 21;
  ImuLog log;
  log.t = VecX::LinSpaced(n, 0.0, (n - 1) / kRateHz);
  log.gyr = Vec3(0.0, 2.0, 0.0).transpose().replicate(n, 1);
  log.acc = Vec3(0.0, 0.0, kGravity).transpose().replicate(n, 1);
  PreintegrationNoise noise;
  noise.gyr_noise_density = 0.01;
  noise.gyr_rate_error = 0.005;
  noise.acc_noise_density = 0.05;
  const KnotInterval k = Preintegrate(log, 0, n - 1, Vec3::Zero(), noise);
  const double dt = 1.0 / kRateHz, m = n - 1;
  const double rate_err = 0.005 * 2.0 * dt;
  EXPECT_NEAR(k.rot_sigma, std::sqrt(m * (0.01 * 0.01 * dt + rate_err * rate_err)), 1e-12);
  EXPECT_NEAR(k.dv_sigma, 0.05 * std::sqrt(m * dt), 1e-12);
}

TEST(SmootherPreintegrationTest, MagMeanOfAConstantFieldIsTheFieldInTheFirstKnotFrame) {
  const RotatingLog r = MakeRotatingLog(80, kStart, kBias, kFieldEnu, kHardIron, 3);
  const int s0 = 12, s1 = 70;  // rotates by more than 1 rad in between
  const KnotInterval k = Preintegrate(r.log, s0, s1, kBias, {});
  ASSERT_GT(AngleBetween(r.q[s0], r.q[s1]), 1.0);
  // Every term ΔR_{s0,k} m_k = R_{s0}^T R_k (R_k^T h_E + b) = R_{s0}^T h_E + ΔR_{s0,k} b, so the
  // mean with the hard iron removed through mag_rot_mean is exactly R_{s0}^T h_E.
  const Vec3 expected = r.q[s0].conjugate() * kFieldEnu;
  EXPECT_LT((k.mag_mean - k.mag_rot_mean * kHardIron - expected).norm(), 1e-9 * kFieldEnu.norm());
  Mat3 rot_mean = Mat3::Zero();
  for (int s = s0 + 1; s <= s1; ++s) rot_mean += (r.q[s0].conjugate() * r.q[s]).toRotationMatrix();
  rot_mean /= (s1 - s0);
  EXPECT_LT((k.mag_rot_mean - rot_mean).cwiseAbs().maxCoeff(), 1e-9);
  // Without hard iron, mag_mean alone is the field in the first knot's frame.
  const RotatingLog clean = MakeRotatingLog(80, kStart, kBias, kFieldEnu, Vec3::Zero(), 3);
  const KnotInterval kc = Preintegrate(clean.log, s0, s1, kBias, {});
  EXPECT_LT((kc.mag_mean - clean.q[s0].conjugate() * kFieldEnu).norm(), 1e-9 * kFieldEnu.norm());
}

TEST(SmootherPreintegrationTest, MagOuterMeanAppliesAnyMatrixBeforeTheRotation) {
  // A sensor whose readings are distorted, m_k = D (R_k^T h_E) + b: the correction A = D⁻¹
  // applied through mag_outer_mean (mean ΔR_{s0,k} A m_k = M vec(A), row-major) and the hard
  // iron through mag_rot_mean give back R_{s0}^T h_E exactly. D is not symmetric, so a
  // transposed M or a column-major vec(A) would fail.
  Mat3 D;
  D << 1.06, 0.05, -0.03, -0.02, 0.95, 0.04, 0.03, -0.01, 1.01;
  RotatingLog r = MakeRotatingLog(80, kStart, kBias, kFieldEnu, Vec3::Zero(), 4);
  for (int k = 0; k < r.log.size(); ++k) {
    r.log.mag.row(k) = (D * r.log.mag.row(k).transpose() + kHardIron).transpose();
  }
  const int s0 = 5, s1 = 60;
  const KnotInterval k = Preintegrate(r.log, s0, s1, kBias, {});
  const Mat3 A = D.inverse();
  Eigen::Matrix<double, 9, 1> vecA;
  for (int j = 0; j < 3; ++j)
    for (int l = 0; l < 3; ++l) vecA[3 * j + l] = A(j, l);
  const Vec3 corrected = k.mag_outer_mean * vecA - k.mag_rot_mean * (A * kHardIron);
  EXPECT_LT((corrected - r.q[s0].conjugate() * kFieldEnu).norm(), 1e-9 * kFieldEnu.norm());
  // Against the direct sum for the identity: M vec(I) is mag_mean.
  Eigen::Matrix<double, 9, 1> vecI;
  vecI << 1, 0, 0, 0, 1, 0, 0, 0, 1;
  EXPECT_LT((k.mag_outer_mean * vecI - k.mag_mean).norm(), 1e-12 * k.mag_mean.norm());
}

}  // namespace
}  // namespace mimu::smoother
