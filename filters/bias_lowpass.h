// Low-pass gyroscope-bias update (Fan, Li, Liu 2018, Section 2.3.3, Eq. 11–12; the scheme of
// Madgwick's thesis 2014 and x-io Fusion's FusionOffset):
//
//   ω_bias = 2π f_c ∫ p · ω dt                                   (11)
//   p = 1 if f_b(ω, ω_min) > t_b else 0                          (12)
//
// where f_b is the time every component of the (bias-corrected) rate has stayed below ω_min.
// Discretised as a first-order low-pass of the raw rate towards which the bias relaxes while
// the sensor is steady: b_k = b_{k-1} + α (ω_k − b_{k-1}), α = 1 − exp(−2π f_c Δt) (≈ 2π f_c Δt,
// the integral of Eq. 11 applied to the residual rate). Used by every filter except the EKF.
#ifndef MIMU_FILTERS_BIAS_LOWPASS_H_
#define MIMU_FILTERS_BIAS_LOWPASS_H_

#include <cmath>

#include "core/conventions.h"
#include "core/params.h"

namespace mimu::filters {

/// The gyro-bias low-pass of every filter's params (key "bias_lowpass" of a filter's JSON).
/// Defaults from the paper's Section 3 (f_c = 0.05 Hz, ω_min = 3°/s, t_b = 2 s).
struct GyroBiasLowpassParams {
  /// Switch, default true; when false the bias stays at initial_bias_rad_s.
  bool enabled = true;
  /// Corner frequency f_c of Eq. 11, Hz (>= 0), default 0.05: a time constant of ~3 s, so the
  /// bias follows drift but not the slow motion a "steady" period may still contain.
  double cutoff_hz = 0.05;
  /// Steady-state threshold ω_min of Eq. 12 on each bias-corrected rate component, deg/s
  /// (>= 0), default 3: rates below it count as steady.
  double rest_threshold_dps = 3.0;
  /// Minimum steady period t_b of Eq. 12 before the bias is updated, s (>= 0), default 2: a
  /// brief pause in a motion is not mistaken for rest.
  double min_rest_s = 2.0;
  /// Bias at start, rad/s (sensor frame), default zero.
  Vec3 initial_bias_rad_s = Vec3::Zero();

  /// The field list (core/params_json.h): JSON keys, ranges, reading and writing.
  template <class V>
  void Visit(V& v) {
    v("enabled", &enabled);
    v("cutoff_hz", &cutoff_hz, io::AtLeast(0.0));
    v("rest_threshold_dps", &rest_threshold_dps, io::AtLeast(0.0));
    v("min_rest_s", &min_rest_s, io::AtLeast(0.0));
    v("initial_bias_rad_s", &initial_bias_rad_s);
  }
};

class GyroBiasLowpass {
 public:
  GyroBiasLowpass() = default;
  GyroBiasLowpass(const GyroBiasLowpassParams& params, double dt);

  /// Feeds one raw rate (rad/s); updates the bias when Eq. 12 holds and returns ω − b.
  Vec3 Update(const Vec3& gyr) {
    if (!params_.enabled) return gyr - bias_;
    const Vec3 corrected = gyr - bias_;
    if (corrected.cwiseAbs().maxCoeff() > rest_threshold_rad_s_) {
      rest_samples_ = 0;
      return corrected;
    }
    if (rest_samples_ <= min_rest_samples_) ++rest_samples_;
    if (rest_samples_ <= min_rest_samples_) return corrected;
    bias_ += alpha_ * corrected;  // Eq. 11 (discrete).
    return gyr - bias_;
  }

  const Vec3& bias() const { return bias_; }
  void set_bias(const Vec3& b) { bias_ = b; }
  /// True while Eq. 12's p = 1 (the bias is being updated).
  bool updating() const { return params_.enabled && rest_samples_ > min_rest_samples_; }
  const GyroBiasLowpassParams& params() const { return params_; }

 private:
  GyroBiasLowpassParams params_;
  // Derived coefficients (computed once in the constructor).
  double alpha_ = 0.0;                 // 1 − exp(−2π f_c Δt)
  double rest_threshold_rad_s_ = 0.0;  // ω_min in rad/s
  int min_rest_samples_ = 0;           // t_b in samples (counted, so no rounding drift)
  // State.
  int rest_samples_ = 0;  // f_b of Eq. 12 in samples (saturates at min_rest_samples_ + 1)
  Vec3 bias_ = Vec3::Zero();
};

}  // namespace mimu::filters

#endif  // MIMU_FILTERS_BIAS_LOWPASS_H_
