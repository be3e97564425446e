#include "filters/ekf.h"

#include <glog/logging.h>

#include <cmath>

#include "filters/filter_common.h"
#include "filters/quat_math.h"

namespace mimu::filters {
namespace {

using Mat4 = Eigen::Matrix4d;
using Mat43 = Eigen::Matrix<double, 4, 3>;
using Mat34 = Eigen::Matrix<double, 3, 4>;
using Mat73 = Eigen::Matrix<double, 7, 3>;
using Vec4d = Eigen::Vector4d;

/// M_R(p): q ⊗ p = M_R(p) q for q, p as [w, x, y, z] columns.
inline Mat4 RightProductMatrix(const Quat& p) {
  const double w = p.w(), x = p.x(), y = p.y(), z = p.z();
  Mat4 M;
  M << w, -x, -y, -z,  //
      x, w, z, -y,     //
      y, -z, w, x,     //
      z, y, -x, w;
  return M;
}

/// Ξ(p): p ⊗ [0, v] = Ξ(p) v.
inline Mat43 Xi(const Quat& p) {
  const double w = p.w(), x = p.x(), y = p.y(), z = p.z();
  Mat43 X;
  X << -x, -y, -z,  //
      w, -z, y,     //
      z, w, -x,     //
      -y, x, w;
  return X;
}

}  // namespace

EkfFilter::EkfFilter(const EkfParams& params, double dt) : FilterBase(params, dt) {
  q_gyr_ = 0.25 * dt * dt * params_.gyr_noise_rad_s * params_.gyr_noise_rad_s;
  q_bias_ = params_.bias_noise_rad_s2 * params_.bias_noise_rad_s2 * dt;
  r_acc_ = params_.acc_noise_g * params_.acc_noise_g;
  r_mag_ = params_.mag_noise_au * params_.mag_noise_au;
  bias_ = params_.initial_bias_rad_s;
  diag_.gyr_bias = bias_;
}

void EkfFilter::Initialize(const Vec3& acc, const Vec3* mag) {
  Initialize(QuatFromAccMag(acc, mag));
}

void EkfFilter::Initialize(const Quat& q_es) {
  q_ = q_es.normalized();
  bias_ = params_.initial_bias_rad_s;
  P_.setZero();
  P_.topLeftCorner<4, 4>().diagonal().setConstant(params_.initial_quat_sigma *
                                                  params_.initial_quat_sigma);
  P_.bottomRightCorner<3, 3>().diagonal().setConstant(params_.initial_bias_sigma_rad_s *
                                                      params_.initial_bias_sigma_rad_s);
  initialized_ = true;
}

void EkfFilter::Predict(const Vec3& gyr) {
  const Quat e = internal::ExpQuat((gyr - bias_) * dt_);
  q_ = (q_ * e).normalized();
  // F = [[A, B], [0, I]] with A = M_R(e), B = −Δt/2 Ξ(q_k); P ← F P F^T + Q blockwise.
  const Mat4 A = RightProductMatrix(e);
  const Mat43 X = Xi(q_);
  const Mat43 B = (-0.5 * dt_) * X;
  const Mat4 Pqq = P_.topLeftCorner<4, 4>();
  const Mat43 Pqb = P_.topRightCorner<4, 3>();
  const Mat3 Pbb = P_.bottomRightCorner<3, 3>();
  const Mat43 U = A * Pqb;
  const Mat43 T = U + B * Pbb;  // new P_qb
  Mat4 Pqq_new = A * Pqq * A.transpose();
  Pqq_new.noalias() += T * B.transpose();
  Pqq_new.noalias() += B * U.transpose();
  Pqq_new.noalias() += q_gyr_ * (X * X.transpose());
  P_.topLeftCorner<4, 4>() = Pqq_new;
  P_.topRightCorner<4, 3>() = T;
  P_.bottomLeftCorner<3, 4>() = T.transpose();
  P_.bottomRightCorner<3, 3>().diagonal().array() += q_bias_;
}

void EkfFilter::UpdateDirection(const Vec3& y, double north, double up, double r) {
  const double w = q_.w(), x = q_.x(), yq = q_.y(), z = q_.z();
  // R(q)^T e_y and R(q)^T e_z in the homogeneous (degree-2) form and their Jacobians in
  // [w, x, y, z].
  const Vec3 ey(2.0 * (x * yq + w * z), w * w - x * x + yq * yq - z * z, 2.0 * (yq * z - w * x));
  const Vec3 ez(2.0 * (x * z - w * yq), 2.0 * (yq * z + w * x), w * w - x * x - yq * yq + z * z);
  Mat34 Jy, Jz;
  Jy << z, yq, x, w,  //
      w, -x, yq, -z,  //
      -x, -w, z, yq;
  Jz << -yq, z, -w, x,  //
      x, w, z, yq,      //
      w, -x, -yq, z;
  const Vec3 h = north * ey + up * ez;
  // The homogeneous h(q) also depends on |q|: project its Jacobian onto the tangent space of the
  // unit sphere, H ← H (I − q qᵀ), so that a measurement whose length differs from the
  // reference's (external acceleration, a disturbed field magnitude) cannot be "explained" by a
  // change of |q|, which the renormalisation would then discard while P keeps the correlation.
  const Eigen::Vector4d qv(w, x, yq, z);
  Mat34 H = (2.0 * north) * Jy + (2.0 * up) * Jz;
  const Vec3 Hq = H * qv;
  H.noalias() -= Hq * qv.transpose();
  const Mat73 PHt = P_.leftCols<4>() * H.transpose();
  Mat3 S = H * PHt.topRows<4>();
  S.diagonal().array() += r;
  const Mat73 K = PHt * S.inverse();
  const Eigen::Matrix<double, 7, 1> dx = K * (y - h);
  q_ = Quat(w + dx[0], x + dx[1], yq + dx[2], z + dx[3]).normalized();
  bias_ += dx.tail<3>();
  P_.noalias() -= K * PHt.transpose();
}

void EkfFilter::Update(const Vec3& gyr, const Vec3& acc, const Vec3* mag) {
  if (!initialized_) {
    Initialize(acc, mag);
    return;
  }
  Predict(bias_lowpass_.Update(gyr));

  diag_.acc_rejected = false;
  const double acc_norm = acc.norm();
  if (acc_norm > 0.0) {
    if (internal::AccRejected(acc_norm, params_.acc_rejection_threshold)) {
      diag_.acc_rejected = true;
    } else {
      UpdateDirection(acc / kGravity, 0.0, 1.0, r_acc_);
    }
  }

  diag_.mag_rejected = false;
  if (mag != nullptr && mag->squaredNorm() > 0.0) {
    const Vec3 up = internal::UpInSensor(q_);
    mag_reference_.Add(*mag, acc);
    if (mag_rejection_.Reject(*mag, up, mag_reference_)) {
      diag_.mag_rejected = true;
    } else {
      const double dip = mag_reference_.dip();
      if (dip != cached_dip_) {
        cached_dip_ = dip;
        cached_cos_dip_ = std::cos(dip);
        cached_sin_dip_ = std::sin(dip);
      }
      UpdateDirection(*mag / mag_reference_.magnitude(), cached_cos_dip_, -cached_sin_dip_, r_mag_);
    }
  }
  P_ = 0.5 * (P_ + P_.transpose()).eval();
  diag_.gyr_bias = bias_ + bias_lowpass_.bias();
}

}  // namespace mimu::filters
