// Extended Kalman filter on the quaternion and gyro bias (EKF; the 7-state filter of Zhang &
// Liao 2017 and many others; Fan et al. 2018 Section 2.4.2, Eq. 13, Table 1: σ_g = 0.001 rad/s,
// σ_a = 0.2 g, σ_m = 0.2 a.u.).
//
//   x = [q_ES (w, x, y, z), b_ω (3)]                                     (13)
//   predict: q_k = q_{k−1} ⊗ Exp((ω_k − b) Δt),  b_k = b_{k−1}
//            F = [[M_R(Exp((ω − b)Δt)), −Δt/2 Ξ(q)], [0, I]],  q ⊗ [0, v] = Ξ(q) v
//            Q = diag(Δt²/4 σ_g² Ξ Ξ^T, σ_b² Δt I)
//   measure: acc/g = R(q)^T e_z + v_a,              R_a = σ_a² I
//            m/|m_ref| = R(q)^T h_ref + v_m,       R_m = σ_m² I
// with h_ref = [0, cos δ, −sin δ] (ENU, magnetic north, dip δ) the predefined reference field;
// δ and |m_ref| are estimated from the initial static period (mag_reference.h) unless given.
// The two measurements are applied sequentially (3×3 inversions); q is renormalised after each
// update. Because the full field vector is a measurement, a magnetic disturbance moves roll and
// pitch too (the paper's test B). The EKF estimates the gyro bias in its state and therefore
// does not use the bias low-pass. A rejected magnetometer sample (mag_rejection.h, off by
// default) is Eq. 10's infinite variance: no magnetometer update.
#ifndef MIMU_FILTERS_EKF_H_
#define MIMU_FILTERS_EKF_H_

#include <Eigen/Core>

#include "core/params.h"
#include "filters/bias_lowpass.h"
#include "filters/filter_base.h"
#include "filters/mag_rejection.h"

namespace mimu::filters {

/// The defaults are preset "paper" (Table 1 for the three σ; the paper gives no others);
/// BroadPreset() is preset "broad". JSON keys: those of Visit().
struct EkfParams {
  /// Gyroscope noise standard deviation σ_g, rad/s per sample (>= 0), default 0.001 (Table 1).
  double gyr_noise_rad_s = 0.001;
  /// Accelerometer measurement noise σ_a, g (> 0), default 0.2 (Table 1).
  double acc_noise_g = 0.2;
  /// Magnetometer measurement noise σ_m, a.u. = units of |m_ref| (> 0), default 0.2 (Table 1).
  double mag_noise_au = 0.2;
  /// Gyro-bias random-walk density σ_b, rad/s/√s (>= 0), default 1e-5: the bias variance grows
  /// by σ_b² Δt per sample (Q above), i.e. a bias nearly constant over a log. The key's
  /// "_rad_s2" suffix does not name the unit; it is kept so that existing params files read.
  double bias_noise_rad_s2 = 1e-5;
  /// Initial standard deviation of each quaternion component (> 0), default 0.1 ≈ 11° of
  /// rotation: loose enough for the first samples to correct the initial orientation.
  double initial_quat_sigma = 0.1;
  /// Initial standard deviation of each bias component, rad/s (>= 0), default 0.0087 = 0.5°/s.
  double initial_bias_sigma_rad_s = 0.5 * kDegToRad;
  /// Initial bias, rad/s (sensor frame), default zero.
  Vec3 initial_bias_rad_s = Vec3::Zero();
  /// Accelerometer samples with | |a|/g − 1 | above this are not used, dimensionless (>= 0),
  /// default 0 = never rejected (the paper's basic algorithm).
  double acc_rejection_threshold = 0.0;
  /// Off by default: the EKF estimates the bias itself (Fan et al. 2018 Section 3); when
  /// enabled, the low-pass runs in front of the filter.
  GyroBiasLowpassParams bias_lowpass = DefaultBiasLowpass();
  MagReferenceParams mag_reference;
  /// Off by default (the basic algorithm, as in the paper's tests B and C).
  MagRejectionParams mag_rejection;

  /// Preset "broad": σ_g = 0.01 rad/s and magnitude rejection at 0.1 a.u., tuned on the BROAD
  /// trials (docs/tuning.md, "Filters").
  static EkfParams BroadPreset() {
    EkfParams p;
    p.gyr_noise_rad_s = 0.01;
    p.mag_rejection.enabled = true;
    p.mag_rejection.magnitude_threshold = 0.1;
    return p;
  }

  static GyroBiasLowpassParams DefaultBiasLowpass() {
    GyroBiasLowpassParams p;
    p.enabled = false;
    return p;
  }

  /// The field list (core/params_json.h): JSON keys, ranges, reading and writing.
  template <class V>
  void Visit(V& v) {
    v("gyr_noise_rad_s", &gyr_noise_rad_s, io::AtLeast(0.0));
    v("acc_noise_g", &acc_noise_g, io::AtLeast(internal::kMinSigma));
    v("mag_noise_au", &mag_noise_au, io::AtLeast(internal::kMinSigma));
    v("bias_noise_rad_s2", &bias_noise_rad_s2, io::AtLeast(0.0));
    v("initial_quat_sigma", &initial_quat_sigma, io::AtLeast(internal::kMinSigma));
    v("initial_bias_sigma_rad_s", &initial_bias_sigma_rad_s, io::AtLeast(0.0));
    v("initial_bias_rad_s", &initial_bias_rad_s);
    internal::VisitSharedParams(v, this);
  }
};

class EkfFilter final : public FilterBase<EkfParams> {
 public:
  using Mat7 = Eigen::Matrix<double, 7, 7>;

  EkfFilter(const EkfParams& params, double dt);

  void Initialize(const Vec3& acc, const Vec3* mag) override;
  void Initialize(const Quat& q_es) override;
  void Update(const Vec3& gyr, const Vec3& acc, const Vec3* mag) override;
  Quat q() const override { return q_; }

  const Mat7& covariance() const { return P_; }

 private:
  void Predict(const Vec3& gyr);
  /// Sequential update with y = R(q)^T d + v for an earth-frame direction d = n e_y + u e_z.
  void UpdateDirection(const Vec3& y, double north, double up, double r);

  // Derived coefficients.
  double q_gyr_ = 0.0;   // Δt²/4 σ_g²
  double q_bias_ = 0.0;  // σ_b² Δt
  double r_acc_ = 0.0;   // σ_a²
  double r_mag_ = 0.0;   // σ_m²
  // State.
  bool initialized_ = false;
  Quat q_ = Quat::Identity();
  Vec3 bias_ = Vec3::Zero();
  Mat7 P_ = Mat7::Identity();
  // cos/sin of the reference dip, recomputed only when the estimate changes.
  double cached_dip_ = 0.0, cached_cos_dip_ = 1.0, cached_sin_dip_ = 0.0;
};

}  // namespace mimu::filters

#endif  // MIMU_FILTERS_EKF_H_
