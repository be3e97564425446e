#include "filters/dlkf.h"

#include <glog/logging.h>

#include <cmath>

#include "filters/filter_common.h"
#include "filters/quat_math.h"

namespace mimu::filters {
namespace {

/// Rotation matrix of a unit quaternion (Hamilton), scalar formula.
inline Mat3 RotationMatrix(const Quat& q) { return q.toRotationMatrix(); }

/// One linear KF predict for a vector fixed in the earth frame, seen from a body that turned by
/// Φ^T over the sample: x ← Φ x, P ← Φ P Φ^T + q_scale ([x]× [x]×^T = |x|² I − x x^T).
inline void PredictVector(const Mat3& phi, double q_scale, Vec3* x, Mat3* P) {
  *x = phi * *x;
  *P = phi * *P * phi.transpose();
  P->noalias() += q_scale * (x->squaredNorm() * Mat3::Identity() - *x * x->transpose());
}

/// Inverse of a symmetric 3×3 matrix by cofactors.
inline Mat3 SymmetricInverse(const Mat3& S) {
  const double a = S(0, 0), b = S(0, 1), c = S(0, 2), d = S(1, 1), e = S(1, 2), f = S(2, 2);
  const double c00 = d * f - e * e, c01 = c * e - b * f, c02 = b * e - c * d;
  const double inv_det = 1.0 / (a * c00 + b * c01 + c * c02);
  Mat3 inv;
  inv(0, 0) = c00 * inv_det;
  inv(0, 1) = inv(1, 0) = c01 * inv_det;
  inv(0, 2) = inv(2, 0) = c02 * inv_det;
  inv(1, 1) = (a * f - c * c) * inv_det;
  inv(1, 2) = inv(2, 1) = (b * c - a * e) * inv_det;
  inv(2, 2) = (a * d - b * b) * inv_det;
  return inv;
}

/// Linear KF update with identity measurement matrix and isotropic noise r: y = x + v. With
/// S = P + r I, P and S commute, so K = P S⁻¹ = I − r S⁻¹ and P⁺ = (I − K) P = r I − r² S⁻¹:
/// one symmetric 3×3 inverse and no matrix product.
inline void UpdateVector(const Vec3& y, double r, Vec3* x, Mat3* P) {
  Mat3 S = *P;
  S.diagonal().array() += r;
  const Mat3 S_inv = SymmetricInverse(S);
  const Vec3 innovation = y - *x;
  *x += innovation - r * (S_inv * innovation);
  *P = -r * r * S_inv;
  P->diagonal().array() += r;
}

/// TRIAD with gravity dominant (Eq. 1–3): R_ES has rows east, north, up, with up = ĝ/|ĝ| and
/// east = (ĥ × up)/|ĥ × up|. Falls back to `fallback` when the vectors are degenerate.
inline Quat Triad(const Vec3& g, const Vec3& h, const Quat& fallback) {
  const double gn = g.norm();
  if (!(gn > 0.0)) return fallback;
  const Vec3 up = g / gn;
  const Vec3 east_raw = h.cross(up);
  const double en = east_raw.norm();
  if (!(en > 1e-12)) return fallback;
  Quat q(internal::TriadRotation(east_raw / en, up));
  q.normalize();
  // Keep the sign continuous with the previous output (q and −q are the same rotation).
  if (q.coeffs().dot(fallback.coeffs()) < 0.0) q.coeffs() = -q.coeffs();
  return q;
}

}  // namespace

DlkfFilter::DlkfFilter(const DlkfParams& params, double dt) : FilterBase(params, dt) {
  q_scale_ = dt * dt * params_.gyr_noise_rad_s * params_.gyr_noise_rad_s;
  r_acc_ = params_.acc_noise_g * params_.acc_noise_g;
  r_mag_ = params_.mag_noise_au * params_.mag_noise_au;
}

void DlkfFilter::InitializeFromVectors(const Quat& q_es) {
  q_ = q_es.normalized();
  const Quat qc = q_.conjugate();
  g_ = qc._transformVector(Vec3::UnitZ());
  h_ = qc._transformVector(mag_reference_.DirectionEnu());
  const double s2 = params_.initial_sigma * params_.initial_sigma;
  P_g_ = s2 * Mat3::Identity();
  P_h_ = s2 * Mat3::Identity();
  a_ext_.setZero();
  d_mag_.setZero();
  initialized_ = true;
}

void DlkfFilter::Initialize(const Vec3& acc, const Vec3* mag) {
  InitializeFromVectors(QuatFromAccMag(acc, mag));
  if (mag != nullptr && mag->norm() > 0.0) {
    h_ = *mag / mag->norm();  // the measured field direction, dip included
    field_dip_known_ = true;
  } else {
    field_dip_known_ = false;
  }
}

void DlkfFilter::Initialize(const Quat& q_es) {
  InitializeFromVectors(q_es);
  field_dip_known_ = mag_reference_.final();
}

void DlkfFilter::Update(const Vec3& gyr, const Vec3& acc, const Vec3* mag) {
  if (!initialized_) {
    Initialize(acc, mag);
    return;
  }
  const Vec3 omega = bias_lowpass_.Update(gyr);
  // Φ = R(Exp(ω Δt))^T maps last sample's body vectors into this sample's body frame.
  const Quat step = internal::ExpQuat(omega * dt_);
  const Mat3 phi = RotationMatrix(step).transpose();
  PredictVector(phi, q_scale_, &g_, &P_g_);
  PredictVector(phi, q_scale_, &h_, &P_h_);

  diag_.acc_rejected = false;
  const double acc_norm = acc.norm();
  if (acc_norm > 0.0) {
    const Vec3 acc_g = acc / kGravity;
    if (internal::AccRejected(acc_norm, params_.acc_rejection_threshold)) {
      diag_.acc_rejected = true;
    } else {
      UpdateVector(acc_g - params_.acc_markov_coeff * a_ext_, r_acc_, &g_, &P_g_);
    }
    a_ext_ = acc_g - g_;
  }

  diag_.mag_rejected = false;
  if (mag != nullptr && mag->squaredNorm() > 0.0) {
    const Vec3 up = g_.normalized();
    mag_reference_.Add(*mag, acc);
    const Vec3 m_au = *mag / mag_reference_.magnitude();
    if (!field_dip_known_) {
      // After Initialize(q): keep the given heading, take the measured dip and magnitude.
      const Quat q_pred = (q_ * step).normalized();
      const Vec3 h_earth = q_pred._transformVector(m_au);
      h_ = q_pred.conjugate()._transformVector(
          Vec3(0.0, std::hypot(h_earth.x(), h_earth.y()), h_earth.z()));
      field_dip_known_ = true;
    }
    if (mag_rejection_.Reject(*mag, up, mag_reference_)) {
      diag_.mag_rejected = true;
    } else {
      UpdateVector(m_au - params_.mag_markov_coeff * d_mag_, r_mag_, &h_, &P_h_);
    }
    d_mag_ = m_au - h_;
  }

  q_ = Triad(g_, h_, q_);
  diag_.gyr_bias = bias_lowpass_.bias();
}

}  // namespace mimu::filters
