// Residuals of the batch smoother. Included only by smoother/problem.cc, so the autodiff
// templates compile in one translation unit.
//
// Parameter blocks (all double arrays):
//   q   4   knot orientation q_ES in Eigen order [x, y, z, w], on ceres::EigenQuaternionManifold
//           (Plus(q, δ) = [sin|δ| δ/|δ|, cos|δ|] ⊗ q: a rotation of 2δ in the EARTH frame).
//   v   3   knot velocity in the earth frame (ENU), m/s
//   b   3   gyro bias of a segment, rad/s
//   f   2   reference field [magnitude, dip (rad)]: h_E = F [0, cos dip, −sin dip] (magnetic
//           north along +y fixes the heading gauge; declination is absorbed in the heading)
//   hi  3   magnetometer hard iron in the (calibrated) sensor frame
//   si  5   magnetometer soft iron, trace-free symmetric correction (SoftIronCorrection)
//   ba  3   accelerometer bias, m/s²
// Every functor stores its measurement and scalar sqrt-information; Create() hides the block
// sizes (style of Ceres' examples/slam/pose_graph_3d).
#ifndef MIMU_SMOOTHER_FACTORS_H_
#define MIMU_SMOOTHER_FACTORS_H_

#include <ceres/autodiff_cost_function.h>
#include <ceres/cost_function.h>
#include <ceres/manifold.h>
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>

#include "core/conventions.h"
#include "smoother/preintegration.h"
#include "smoother/state.h"

namespace mimu::smoother {

template <typename T>
using Vec3T = Eigen::Matrix<T, 3, 1>;
template <typename T>
using QuatT = Eigen::Quaternion<T>;

/// Rotation vector of a quaternion near identity: Log(q) ≈ 2 sign(w) vec(q). The relative
/// error is θ²/24 (< 4e-5 for θ < 2°), irrelevant for residuals that vanish at the optimum,
/// and, unlike atan2, smooth for autodiff at q = identity.
template <typename T>
Vec3T<T> SmallLog(const QuatT<T>& q) {
  const T s = q.w() < T(0) ? T(-2) : T(2);
  return s * q.vec();
}

/// Gyroscope: preintegrated rotation between knots i and j with first-order bias correction
/// (Forster et al. 2017, Eq. 45):
///   r = Log( (ΔR̄ Exp(J_b (b − b̄)))^T · R_i^T R_j ) / σ_rot.
/// Frames: ΔR maps the sensor frame at knot j into the sensor frame at knot i.
/// kWithScale adds a gyro scale/misalignment block S (9 entries, row-major) corrected the same
/// way, Exp(J_b (b − b̄) + J_s s); it is a separate instantiation because autodiff cost grows
/// with the number of parameters even when a block is held constant.
template <bool kWithScale>
struct GyroFactorT {
  explicit GyroFactorT(const KnotInterval& k)
      : dR(k.dR), J_b(k.J_bias), J_s(k.J_scale), b_lin(k.bias_lin), sqrt_info(1.0 / k.rot_sigma) {}

  template <typename T>
  bool Residual(const T* qi_p, const T* qj_p, const T* b_p, const T* s_p, T* r_p) const {
    const Eigen::Map<const QuatT<T>> qi(qi_p), qj(qj_p);
    const Eigen::Map<const Vec3T<T>> b(b_p);
    Vec3T<T> phi = J_b.cast<T>() * (b - b_lin.cast<T>());
    if (s_p != nullptr) {
      const Eigen::Map<const Eigen::Matrix<T, 9, 1>> scale(s_p);
      phi += J_s.cast<T>() * scale;
    }
    // First-order Exp(φ): exact enough for corrections of < 0.1 rad over one interval.
    const QuatT<T> corr(T(1), T(0.5) * phi.x(), T(0.5) * phi.y(), T(0.5) * phi.z());
    const QuatT<T> dR_b = dR.cast<T>() * corr;
    const QuatT<T> err = dR_b.conjugate() * (qi.conjugate() * qj);
    Eigen::Map<Vec3T<T>> r(r_p);
    r = T(sqrt_info) * SmallLog(err);
    return true;
  }
  template <typename T>
  bool operator()(const T* qi, const T* qj, const T* b, T* r) const {
    return Residual<T>(qi, qj, b, nullptr, r);
  }
  template <typename T>
  bool operator()(const T* qi, const T* qj, const T* b, const T* s, T* r) const {
    return Residual<T>(qi, qj, b, s, r);
  }

  /// The factor the smoother uses: hand-written Jacobians without the scale block
  /// (GyroFactorAnalytic), autodiff with it.
  static ceres::CostFunction* Create(const KnotInterval& k);
  /// Autodiff of Residual() (the reference the analytic Jacobians are tested against).
  static ceres::CostFunction* CreateAutoDiff(const KnotInterval& k) {
    if constexpr (kWithScale) {
      return new ceres::AutoDiffCostFunction<GyroFactorT, 3, 4, 4, 3, 9>(new GyroFactorT(k));
    } else {
      return new ceres::AutoDiffCostFunction<GyroFactorT, 3, 4, 4, 3>(new GyroFactorT(k));
    }
  }

  const Quat dR;
  const Mat3 J_b;
  const Eigen::Matrix<double, 3, 9> J_s;
  const Vec3 b_lin;
  const double sqrt_info;
};
using GyroFactor = GyroFactorT<false>;
using GyroScaleFactor = GyroFactorT<true>;

namespace internal {

/// The 4x4 matrices of quaternion products on Eigen's coefficient order [x, y, z, w]:
/// a ⊗ b = QuatLeft(a) b = QuatRight(b) a.
inline Eigen::Matrix4d QuatLeft(const Quat& a) {
  Eigen::Matrix4d m;
  m.topLeftCorner<3, 3>() = a.w() * Mat3::Identity() + Skew(a.vec());
  m.topRightCorner<3, 1>() = a.vec();
  m.bottomLeftCorner<1, 3>() = -a.vec().transpose();
  m(3, 3) = a.w();
  return m;
}
inline Eigen::Matrix4d QuatRight(const Quat& b) {
  Eigen::Matrix4d m;
  m.topLeftCorner<3, 3>() = b.w() * Mat3::Identity() - Skew(b.vec());
  m.topRightCorner<3, 1>() = b.vec();
  m.bottomLeftCorner<1, 3>() = -b.vec().transpose();
  m(3, 3) = b.w();
  return m;
}

}  // namespace internal

/// GyroFactor with hand-written Jacobians (it and VelocityFactor are most of the problem's
/// residuals; docs/tuning.md has the time saved). The residual is GyroFactor::Residual itself.
/// With E = (ΔR̄ ⊗ corr)* and P = q_i* ⊗ q_j, err = E ⊗ P and r = ±2 σ⁻¹ vec(err) (the sign of
/// SmallLog is constant almost everywhere), so, in the ambient quaternion coordinates,
///   ∂err/∂q_i = L(E) R(q_j) C,  ∂err/∂q_j = L(E) L(q_i*),  C = diag(−1, −1, −1, 1),
///   ∂err/∂b = R(ΔR̄* ⊗ P) ∂corr*/∂φ J_b, with corr* = [−φ/2, 1] (err = corr* ⊗ ΔR̄* ⊗ P).
class GyroFactorAnalytic final : public ceres::SizedCostFunction<3, 4, 4, 3> {
 public:
  explicit GyroFactorAnalytic(const KnotInterval& k) : f_(k) {}
  bool Evaluate(double const* const* p, double* r, double** jac) const override {
    f_.Residual<double>(p[0], p[1], p[2], nullptr, r);
    if (jac == nullptr) return true;
    using internal::QuatLeft;
    using internal::QuatRight;
    using RowMajor34 = Eigen::Matrix<double, 3, 4, Eigen::RowMajor>;
    const Eigen::Map<const Quat> qi(p[0]), qj(p[1]);
    const Eigen::Map<const Vec3> b(p[2]);
    const Vec3 phi = f_.J_b * (b - f_.b_lin);
    const Quat corr(1.0, 0.5 * phi.x(), 0.5 * phi.y(), 0.5 * phi.z());
    const Quat E = (f_.dR * corr).conjugate();
    const Quat P = qi.conjugate() * qj;
    const double k = ((E * P).w() < 0.0 ? -2.0 : 2.0) * f_.sqrt_info;
    if (jac[0] != nullptr) {
      Eigen::Matrix4d m = QuatLeft(E) * QuatRight(qj);
      m.leftCols<3>() *= -1.0;
      Eigen::Map<RowMajor34> j(jac[0]);
      j = k * m.topRows<3>();
    }
    if (jac[1] != nullptr) {
      Eigen::Map<RowMajor34> j(jac[1]);
      j = k * (QuatLeft(E) * QuatLeft(qi.conjugate())).topRows<3>();
    }
    if (jac[2] != nullptr) {
      const Quat Q = f_.dR.conjugate() * P;
      Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> j(jac[2]);
      j = (-0.5 * k) * QuatRight(Q).topLeftCorner<3, 3>() * f_.J_b;
    }
    return true;
  }

 private:
  const GyroFactor f_;
};

template <bool kWithScale>
ceres::CostFunction* GyroFactorT<kWithScale>::Create(const KnotInterval& k) {
  if constexpr (kWithScale) {
    return CreateAutoDiff(k);
  } else {
    return new GyroFactorAnalytic(k);
  }
}

/// Accelerometer as velocity increments: the specific force a = R^T (a_E − g_E) integrated
/// between knots gives v_j = v_i + g_E Δt + R_i Δv, so (Forster et al. 2017, Eq. 37)
///   r = ( R_i^T (v_j − v_i − g_E Δt) − (Δv + J_ba b_a) ) / σ_Δv.
/// External accelerations are not noise here: they are absorbed by the velocity states, and
/// only the bounded-velocity prior ties them to gravity, so inclination stays right during
/// sustained accelerations that would tilt a direction-only accelerometer factor.
struct VelocityFactor {
  VelocityFactor(const KnotInterval& k)
      : dv(k.dv), J_ba(k.J_dv_acc_bias), dt(k.dt), sqrt_info(1.0 / k.dv_sigma) {}

  template <typename T>
  bool operator()(const T* qi_p, const T* vi_p, const T* vj_p, const T* ba_p, T* r_p) const {
    const Eigen::Map<const QuatT<T>> qi(qi_p);
    const Eigen::Map<const Vec3T<T>> vi(vi_p), vj(vj_p), ba(ba_p);
    Vec3T<T> dv_world = vj - vi;
    dv_world.z() += T(kGravity * dt);  // − g_E Δt with g_E = [0, 0, −g]
    const Vec3T<T> pred = qi.conjugate() * dv_world;
    Eigen::Map<Vec3T<T>> r(r_p);
    r = T(sqrt_info) * (pred - dv.cast<T>() - J_ba.cast<T>() * ba);
    return true;
  }

  /// The factor the smoother uses: hand-written Jacobians (VelocityFactorAnalytic).
  static ceres::CostFunction* Create(const KnotInterval& k);
  /// Autodiff of operator() (the reference the analytic Jacobians are tested against).
  static ceres::CostFunction* CreateAutoDiff(const KnotInterval& k) {
    return new ceres::AutoDiffCostFunction<VelocityFactor, 3, 4, 3, 3, 3>(new VelocityFactor(k));
  }

  const Vec3 dv;
  const Mat3 J_ba;
  const double dt;
  const double sqrt_info;
};

/// VelocityFactor with hand-written Jacobians; the residual is VelocityFactor's operator().
/// Eigen rotates u = v_j − v_i − g_E Δt by q_i* as f = u − 2w (a × u) + 2 a × (a × u), with
/// a = vec(q_i), w = q_i.w, so in the ambient quaternion coordinates
///   ∂f/∂a = 2w [u]x + 2 (a uᵀ + (a·u) I − 2 u aᵀ),  ∂f/∂w = −2 a × u,
///   ∂f/∂u = M = I − 2w [a]x + 2 [a]x²  (= R_iᵀ for a unit q_i).
class VelocityFactorAnalytic final : public ceres::SizedCostFunction<3, 4, 3, 3, 3> {
 public:
  explicit VelocityFactorAnalytic(const KnotInterval& k) : f_(k) {}
  bool Evaluate(double const* const* p, double* r, double** jac) const override {
    f_(p[0], p[1], p[2], p[3], r);
    if (jac == nullptr) return true;
    using RowMajor33 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
    const Eigen::Map<const Vec3> a(p[0]), vi(p[1]), vj(p[2]);
    const double w = p[0][3];
    Vec3 u = vj - vi;
    u.z() += kGravity * f_.dt;
    const double s = f_.sqrt_info;
    if (jac[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> jq(jac[0]);
      jq.leftCols<3>() =
          s * (2.0 * w * Skew(u) +
               2.0 * (a * u.transpose() + a.dot(u) * Mat3::Identity() - 2.0 * u * a.transpose()));
      jq.col(3) = (-2.0 * s) * a.cross(u);
    }
    if (jac[1] != nullptr || jac[2] != nullptr) {
      const Mat3 A = Skew(a);
      const Mat3 M = Mat3::Identity() - 2.0 * w * A + 2.0 * A * A;
      if (jac[1] != nullptr) Eigen::Map<RowMajor33>{jac[1]} = -s * M;
      if (jac[2] != nullptr) Eigen::Map<RowMajor33>{jac[2]} = s * M;
    }
    if (jac[3] != nullptr) Eigen::Map<RowMajor33>{jac[3]} = -s * f_.J_ba;
    return true;
  }

 private:
  const VelocityFactor f_;
};

inline ceres::CostFunction* VelocityFactor::Create(const KnotInterval& k) {
  return new VelocityFactorAnalytic(k);
}

/// Zero-mean velocity prior: r = v / σ_v,eff. Motion-capture volumes and human motion keep
/// velocity bounded; with the correlation time τ the information per knot is Δt/(σ_v² τ).
struct VelocityPrior {
  explicit VelocityPrior(double sqrt_info) : sqrt_info(sqrt_info) {}
  template <typename T>
  bool operator()(const T* v_p, T* r_p) const {
    for (int i = 0; i < 3; ++i) r_p[i] = T(sqrt_info) * v_p[i];
    return true;
  }
  static ceres::CostFunction* Create(double sqrt_info) {
    return new ceres::AutoDiffCostFunction<VelocityPrior, 3, 3>(new VelocityPrior(sqrt_info));
  }
  const double sqrt_info;
};

/// Magnetometer, full vector, in the earth frame:
///   m_S = m̄ − D̄ h_i          (knot-frame mean with hard iron removed)
///   r   = ( R_i m_S − F [0, cos δ, −sin δ] ) / σ_m
/// with F the field magnitude and δ the dip (Fan et al. 2018, Eq. 17).
struct MagFullFactor {
  MagFullFactor(const KnotInterval& k, double sqrt_info)
      : m(k.mag_mean), D(k.mag_rot_mean), sqrt_info(sqrt_info) {}

  template <typename T>
  bool operator()(const T* q_p, const T* f_p, const T* hi_p, T* r_p) const {
    const Eigen::Map<const QuatT<T>> q(q_p);
    const Eigen::Map<const Vec3T<T>> hi(hi_p);
    const Vec3T<T> mS = m.cast<T>() - D.cast<T>() * hi;
    FieldResidual(q, mS, f_p, sqrt_info, r_p);
    return true;
  }

  /// r = sqrt_info (q m_S − F [0, cos δ, −sin δ]), f = [F, δ].
  template <typename T>
  static void FieldResidual(const Eigen::Map<const QuatT<T>>& q, const Vec3T<T>& mS, const T* f_p,
                            double sqrt_info, T* r_p) {
    using std::cos;
    using std::sin;
    const Vec3T<T> h(T(0), f_p[0] * cos(f_p[1]), -f_p[0] * sin(f_p[1]));
    Eigen::Map<Vec3T<T>> r(r_p);
    r = T(sqrt_info) * (q * mS - h);
  }

  static ceres::CostFunction* Create(const KnotInterval& k, double sqrt_info) {
    return new ceres::AutoDiffCostFunction<MagFullFactor, 3, 4, 2, 3>(
        new MagFullFactor(k, sqrt_info));
  }

  const Vec3 m;
  const Mat3 D;
  const double sqrt_info;
};

/// Magnetometer, full vector with a joint soft iron: the knot-frame mean of A (m_k − b),
///   m̄_A = mean ΔR_k A m_k − D̄ A b = M vec(A) − D̄ A b   (M = mag_outer_mean),
/// against h_E as in MagFullFactor. Blocks q (4), f (2), hi (3), si (5).
struct MagFullSoftFactor {
  MagFullSoftFactor(const KnotInterval& k, double sqrt_info)
      : M(k.mag_outer_mean), D(k.mag_rot_mean), sqrt_info(sqrt_info) {}

  template <typename T>
  bool operator()(const T* q_p, const T* f_p, const T* hi_p, const T* si_p, T* r_p) const {
    const Eigen::Map<const QuatT<T>> q(q_p);
    const Eigen::Map<const Vec3T<T>> hi(hi_p);
    const Vec3T<T> mS = internal::SoftIronKnotMean<T>(M, D, internal::SoftIronCorrection(si_p), hi);
    MagFullFactor::FieldResidual(q, mS, f_p, sqrt_info, r_p);
    return true;
  }

  static ceres::CostFunction* Create(const KnotInterval& k, double sqrt_info) {
    return new ceres::AutoDiffCostFunction<MagFullSoftFactor, 3, 4, 2, 3, 5>(
        new MagFullSoftFactor(k, sqrt_info));
  }

  const Eigen::Matrix<double, 3, 9> M;
  const Mat3 D;
  const double sqrt_info;
};

/// Magnetometer, heading only: the sine of the angle between the horizontal part of the
/// earth-frame field and magnetic north,
///   m_E = R_i (m̄ − D̄ h_i),   r = F_h / σ_m · m_E,x / |m_E,xy|.
/// Wrapped in HeadingOnlyJacobian, so it can only rotate the knot about the earth's vertical
/// axis: roll and pitch never see the magnetometer (the decoupling of Fan et al. 2018,
/// Sec. 2.1; cf. the virtual-east construction of Sec. 2.1.2).
struct MagHeadingFactor {
  MagHeadingFactor(const KnotInterval& k, double sqrt_info)
      : m(k.mag_mean), D(k.mag_rot_mean), sqrt_info(sqrt_info) {}

  template <typename T>
  bool operator()(const T* q_p, const T* hi_p, T* r_p) const {
    const Eigen::Map<const QuatT<T>> q(q_p);
    const Eigen::Map<const Vec3T<T>> hi(hi_p);
    const Vec3T<T> mE = q * (m.cast<T>() - D.cast<T>() * hi);
    using std::sqrt;
    const T horiz = sqrt(mE.x() * mE.x() + mE.y() * mE.y() + T(1e-12));
    r_p[0] = T(sqrt_info) * mE.x() / horiz;
    return true;
  }

  static ceres::CostFunction* Create(const KnotInterval& k, double sqrt_info) {
    return new ceres::AutoDiffCostFunction<MagHeadingFactor, 1, 4, 3>(
        new MagHeadingFactor(k, sqrt_info));
  }

  const Vec3 m;
  const Mat3 D;
  const double sqrt_info;
};

/// Magnetometer magnitude (orientation-free, the sphere fit of hard-iron calibration):
///   r = ( |m̄ − D̄ h_i| − F ) / σ_m.
/// Used with a jointly estimated hard iron, whose size heading residuals cannot see.
struct MagNormFactor {
  MagNormFactor(const KnotInterval& k, double sqrt_info)
      : m(k.mag_mean), D(k.mag_rot_mean), sqrt_info(sqrt_info) {}

  template <typename T>
  bool operator()(const T* f_p, const T* hi_p, T* r_p) const {
    const Eigen::Map<const Vec3T<T>> hi(hi_p);
    const Vec3T<T> mS = m.cast<T>() - D.cast<T>() * hi;
    r_p[0] = T(sqrt_info) * (mS.norm() - f_p[0]);
    return true;
  }

  static ceres::CostFunction* Create(const KnotInterval& k, double sqrt_info) {
    return new ceres::AutoDiffCostFunction<MagNormFactor, 1, 2, 3>(new MagNormFactor(k, sqrt_info));
  }

  const Vec3 m;
  const Mat3 D;
  const double sqrt_info;
};

/// Wraps a cost function whose first parameter block is a quaternion on
/// EigenQuaternionManifold and removes the earth-frame x/y (tilt) directions from its
/// Jacobian: J' = J P Π P^T with P the manifold's PlusJacobian (orthonormal columns for unit
/// q) and Π = diag(0, 0, 1). Ceres then sees J' P = J P Π: the factor moves only heading.
class HeadingOnlyJacobian : public ceres::CostFunction {
 public:
  explicit HeadingOnlyJacobian(ceres::CostFunction* inner) : inner_(inner) {
    set_num_residuals(inner->num_residuals());
    *mutable_parameter_block_sizes() = inner->parameter_block_sizes();
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    if (!inner_->Evaluate(parameters, residuals, jacobians)) return false;
    if (jacobians == nullptr || jacobians[0] == nullptr) return true;
    Eigen::Matrix<double, 4, 3, Eigen::RowMajor> P;
    manifold_.PlusJacobian(parameters[0], P.data());
    // With Π = e_z e_zᵀ, J P Π Pᵀ = (J p) pᵀ for p = P e_z: one dot product and one scaling
    // per residual row, without dynamic-size temporaries (this runs for every clean knot).
    const Eigen::Vector4d p = P.col(2);
    for (int r = 0; r < num_residuals(); ++r) {
      Eigen::Map<Eigen::RowVector4d> row(jacobians[0] + 4 * r);
      row = row.dot(p.transpose()) * p.transpose();
    }
    return true;
  }

 private:
  std::unique_ptr<ceres::CostFunction> inner_;
  ceres::EigenQuaternionManifold manifold_;
};

/// Rest: the sensor does not rotate between knots i and j: r = Log(R_i^T R_j) / σ_rest.
struct RestFactor {
  explicit RestFactor(double sqrt_info) : sqrt_info(sqrt_info) {}
  template <typename T>
  bool operator()(const T* qi_p, const T* qj_p, T* r_p) const {
    const Eigen::Map<const QuatT<T>> qi(qi_p), qj(qj_p);
    Eigen::Map<Vec3T<T>> r(r_p);
    r = T(sqrt_info) * SmallLog(QuatT<T>(qi.conjugate() * qj));
    return true;
  }
  static ceres::CostFunction* Create(double sqrt_info) {
    return new ceres::AutoDiffCostFunction<RestFactor, 3, 4, 4>(new RestFactor(sqrt_info));
  }
  const double sqrt_info;
};

/// Random walk between consecutive 3-vectors (gyro bias segments): r = (x_j − x_i) / σ.
struct RandomWalkFactor {
  explicit RandomWalkFactor(double sqrt_info) : sqrt_info(sqrt_info) {}
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    for (int i = 0; i < 3; ++i) r[i] = T(sqrt_info) * (b[i] - a[i]);
    return true;
  }
  static ceres::CostFunction* Create(double sqrt_info) {
    return new ceres::AutoDiffCostFunction<RandomWalkFactor, 3, 3, 3>(
        new RandomWalkFactor(sqrt_info));
  }
  const double sqrt_info;
};

/// Zero-mean isotropic prior on the 9 entries of the gyro scale/misalignment matrix.
struct ScalePrior {
  explicit ScalePrior(double sqrt_info) : sqrt_info(sqrt_info) {}
  template <typename T>
  bool operator()(const T* s, T* r) const {
    for (int i = 0; i < 9; ++i) r[i] = T(sqrt_info) * s[i];
    return true;
  }
  static ceres::CostFunction* Create(double sqrt_info) {
    return new ceres::AutoDiffCostFunction<ScalePrior, 9, 9>(new ScalePrior(sqrt_info));
  }
  const double sqrt_info;
};

/// Isotropic Gaussian prior on a 3-vector: r = (x − x̄) / σ.
struct Vec3Prior {
  Vec3Prior(const Vec3& mean, double sqrt_info) : mean(mean), sqrt_info(sqrt_info) {}
  template <typename T>
  bool operator()(const T* x, T* r) const {
    for (int i = 0; i < 3; ++i) r[i] = T(sqrt_info) * (x[i] - T(mean[i]));
    return true;
  }
  static ceres::CostFunction* Create(const Vec3& mean, double sqrt_info) {
    return new ceres::AutoDiffCostFunction<Vec3Prior, 3, 3>(new Vec3Prior(mean, sqrt_info));
  }
  const Vec3 mean;
  const double sqrt_info;
};

/// Heading gauge for 6-axis problems: without a magnetometer the cost is invariant to a
/// common rotation about the earth's vertical, so the first knot's heading is pinned to its
/// initial value: r = [Log(q ⊗ q̄*)]_z / σ.
struct HeadingGauge {
  HeadingGauge(const Quat& q0, double sqrt_info) : q0_inv(q0.conjugate()), sqrt_info(sqrt_info) {}
  template <typename T>
  bool operator()(const T* q_p, T* r) const {
    const Eigen::Map<const QuatT<T>> q(q_p);
    r[0] = T(sqrt_info) * SmallLog(QuatT<T>(q * q0_inv.cast<T>())).z();
    return true;
  }
  static ceres::CostFunction* Create(const Quat& q0, double sqrt_info) {
    return new ceres::AutoDiffCostFunction<HeadingGauge, 1, 4>(new HeadingGauge(q0, sqrt_info));
  }
  const Quat q0_inv;
  const double sqrt_info;
};

}  // namespace mimu::smoother

#endif  // MIMU_SMOOTHER_FACTORS_H_
