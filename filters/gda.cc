#include "filters/gda.h"

#include <glog/logging.h>

#include <cmath>

#include "filters/filter_common.h"
#include "filters/quat_math.h"

namespace mimu::filters {
namespace {

/// q_ENU_NWU: maps Madgwick's earth frame (x north, y west, z up) into ENU, a +90° yaw.
const Quat& QuatEnuNwu() {
  static const Quat kQ(std::sqrt(0.5), 0.0, 0.0, std::sqrt(0.5));
  return kQ;
}

/// Accumulates J_g^T f_g (Madgwick 2011 Eq. 25–26) into grad for unit a; returns f_g in f.
inline void AddGravityGradient(const Quat& q, const Vec3& a, Eigen::Vector4d* grad, Vec3* f) {
  const double q0 = q.w(), q1 = q.x(), q2 = q.y(), q3 = q.z();
  const double f1 = 2.0 * (q1 * q3 - q0 * q2) - a.x();
  const double f2 = 2.0 * (q0 * q1 + q2 * q3) - a.y();
  const double f3 = 2.0 * (0.5 - q1 * q1 - q2 * q2) - a.z();
  (*grad)[0] += -2.0 * q2 * f1 + 2.0 * q1 * f2;
  (*grad)[1] += 2.0 * q3 * f1 + 2.0 * q0 * f2 - 4.0 * q1 * f3;
  (*grad)[2] += -2.0 * q0 * f1 + 2.0 * q3 * f2 - 4.0 * q2 * f3;
  (*grad)[3] += 2.0 * q1 * f1 + 2.0 * q2 * f2;
  if (f != nullptr) *f = Vec3(f1, f2, f3);
}

/// Accumulates J_b^T f_b (Madgwick 2011 Eq. 29–30) into grad for unit m, with the reference
/// b = [0, b_x, 0, b_z] of Eq. 45–46 built from h = q ⊗ m ⊗ q*; returns f_b in f.
inline void AddFieldGradient(const Quat& q, const Vec3& m, Eigen::Vector4d* grad, Vec3* f) {
  const double q0 = q.w(), q1 = q.x(), q2 = q.y(), q3 = q.z();
  const Vec3 h = internal::Rotate(q, m);                       // Eq. 45
  const double bx = std::sqrt(h.x() * h.x() + h.y() * h.y());  // Eq. 46: b_x (not 2 b_x)
  const double bz = h.z();
  const double f1 = 2.0 * bx * (0.5 - q2 * q2 - q3 * q3) + 2.0 * bz * (q1 * q3 - q0 * q2) - m.x();
  const double f2 = 2.0 * bx * (q1 * q2 - q0 * q3) + 2.0 * bz * (q0 * q1 + q2 * q3) - m.y();
  const double f3 = 2.0 * bx * (q0 * q2 + q1 * q3) + 2.0 * bz * (0.5 - q1 * q1 - q2 * q2) - m.z();
  (*grad)[0] += -2.0 * bz * q2 * f1 + (-2.0 * bx * q3 + 2.0 * bz * q1) * f2 + 2.0 * bx * q2 * f3;
  (*grad)[1] += 2.0 * bz * q3 * f1 + (2.0 * bx * q2 + 2.0 * bz * q0) * f2 +
                (2.0 * bx * q3 - 4.0 * bz * q1) * f3;
  (*grad)[2] += (-4.0 * bx * q2 - 2.0 * bz * q0) * f1 + (2.0 * bx * q1 + 2.0 * bz * q3) * f2 +
                (2.0 * bx * q0 - 4.0 * bz * q2) * f3;
  (*grad)[3] += (-4.0 * bx * q3 + 2.0 * bz * q1) * f1 + (-2.0 * bx * q0 + 2.0 * bz * q2) * f2 +
                2.0 * bx * q1 * f3;
  if (f != nullptr) *f = Vec3(f1, f2, f3);
}

}  // namespace

GdaFilter::GdaFilter(const GdaParams& params, double dt) : FilterBase(params, dt) {}

void GdaFilter::Initialize(const Vec3& acc, const Vec3* mag) {
  Initialize(QuatFromAccMag(acc, mag));
}

void GdaFilter::Initialize(const Quat& q_es) {
  q_nwu_ = (QuatEnuNwu().conjugate() * q_es).normalized();
  initialized_ = true;
}

Quat GdaFilter::q() const { return (QuatEnuNwu() * q_nwu_).normalized(); }

Eigen::Matrix<double, 6, 1> GdaFilter::Objective(const Quat& q_es, const Vec3& acc,
                                                 const Vec3& mag) {
  const Quat q_nwu = (QuatEnuNwu().conjugate() * q_es).normalized();
  Eigen::Vector4d unused = Eigen::Vector4d::Zero();
  Vec3 fg, fb;
  AddGravityGradient(q_nwu, acc.normalized(), &unused, &fg);
  AddFieldGradient(q_nwu, mag.normalized(), &unused, &fb);
  Eigen::Matrix<double, 6, 1> f;
  f << fg, fb;
  return f;
}

void GdaFilter::Update(const Vec3& gyr, const Vec3& acc, const Vec3* mag) {
  if (!initialized_) {
    Initialize(acc, mag);
    return;
  }
  const Vec3 omega = bias_lowpass_.Update(gyr);
  q_nwu_ = internal::GyroStep(q_nwu_, omega, dt_);  // q̇_ω part of Eq. 42, integrated exactly

  diag_.acc_rejected = false;
  diag_.mag_rejected = false;
  const double acc_norm = acc.norm();
  if (acc_norm > 0.0) {
    if (internal::AccRejected(acc_norm, params_.acc_rejection_threshold)) {
      diag_.acc_rejected = true;
    }
  }
  Eigen::Vector4d grad = Eigen::Vector4d::Zero();
  bool use_acc = acc_norm > 0.0 && !diag_.acc_rejected;
  if (use_acc) AddGravityGradient(q_nwu_, acc / acc_norm, &grad, nullptr);
  if (mag != nullptr) {
    const double mag_norm = mag->norm();
    if (mag_norm > 0.0) {
      const Vec3 up = internal::UpInSensor(q_nwu_);
      mag_reference_.Add(*mag, acc);
      if (mag_rejection_.Reject(*mag, up, mag_reference_)) {
        diag_.mag_rejected = true;
      } else if (use_acc) {
        // The MARG objective of Eq. 31 needs both; without acc, Madgwick has no mag-only update.
        AddFieldGradient(q_nwu_, *mag / mag_norm, &grad, nullptr);
      }
    }
  }
  const double grad_norm = grad.norm();
  if (grad_norm > 0.0) {
    // Eq. 44: q_k = q_ω,k − β Δt ∇f/|∇f|.
    const double step = params_.beta * dt_ / grad_norm;
    q_nwu_ = Quat(q_nwu_.w() - step * grad[0], q_nwu_.x() - step * grad[1],
                  q_nwu_.y() - step * grad[2], q_nwu_.z() - step * grad[3]);
    q_nwu_.normalize();
  }
  diag_.gyr_bias = bias_lowpass_.bias();
}

}  // namespace mimu::filters
