// Mahony explicit complementary filter (Mahony, Hamel, Pflimlin 2008, IEEE TAC 53:1203, Eq. 32
// "explicit complementary filter with bias correction"), the classic baseline:
//
//   ω_mes = Σ_i k_i v_i × v̂_i,   v̂_i = R̂^T v_i,E                  (vectorial error)
//   q̇ = ½ q ⊗ (ω_y − b̂ + k_P ω_mes),   ḃ = −k_I ω_mes
//
// with v_1 the measured (normalised) specific force against the earth's up axis, and v_2 the
// measured field direction against a reference whose dip follows the measurement (the MARG
// variant of Madgwick's MahonyAHRS: b = [0, |h_horizontal|, h_up] with h = R̂ m), so the
// magnetometer acts on roll and pitch too (it is not decoupled). The gyro-bias low-pass of
// bias_lowpass.h runs before the filter (Fan et al. 2018, Section 3); the filter's own integral
// term adds to it.
#ifndef MIMU_FILTERS_MAHONY_H_
#define MIMU_FILTERS_MAHONY_H_

#include "core/params.h"
#include "filters/bias_lowpass.h"
#include "filters/filter_base.h"
#include "filters/mag_rejection.h"

namespace mimu::filters {

/// The defaults are preset "paper" (Mahony is not in the paper's Table 1; k_P is that of Mahony
/// et al. 2008's experiments); BroadPreset() is preset "broad". JSON keys: those of Visit().
struct MahonyParams {
  /// Proportional gain k_P, rad/s per unit vector error (>= 0), default 1 (Mahony et al. 2008).
  double kp = 1.0;
  /// Integral gain k_I, rad/s² per unit vector error (>= 0), default 0 = no integral bias
  /// estimate: the bias low-pass estimates the bias as for the paper's filters (Mahony et al.
  /// 2008 used 0.3).
  double ki = 0.0;
  /// Weight k_1 of the accelerometer error, dimensionless (>= 0), default 1.
  double acc_weight = 1.0;
  /// Weight k_2 of the magnetometer error, dimensionless (>= 0), default 1.
  double mag_weight = 1.0;
  /// Accelerometer samples with | |a|/g − 1 | above this are not used, dimensionless (>= 0),
  /// default 0 = never rejected (the basic algorithm).
  double acc_rejection_threshold = 0.0;
  GyroBiasLowpassParams bias_lowpass;
  MagReferenceParams mag_reference;
  /// Off by default: the basic algorithm.
  MagRejectionParams mag_rejection;

  /// Preset "broad": k_P = 0.1, k_I = 0, magnitude rejection at 0.05 a.u., tuned on the BROAD
  /// trials; a non-zero k_I lets magnetic disturbances into the bias (docs/tuning.md,
  /// "Filters").
  static MahonyParams BroadPreset() {
    MahonyParams p;
    p.kp = 0.1;
    p.mag_rejection.enabled = true;
    return p;
  }

  /// The field list (core/params_json.h): JSON keys, ranges, reading and writing.
  template <class V>
  void Visit(V& v) {
    v("kp", &kp, io::AtLeast(0.0));
    v("ki", &ki, io::AtLeast(0.0));
    v("acc_weight", &acc_weight, io::AtLeast(0.0));
    v("mag_weight", &mag_weight, io::AtLeast(0.0));
    internal::VisitSharedParams(v, this);
  }
};

class MahonyFilter final : public FilterBase<MahonyParams> {
 public:
  MahonyFilter(const MahonyParams& params, double dt);

  void Initialize(const Vec3& acc, const Vec3* mag) override;
  void Initialize(const Quat& q_es) override;
  void Update(const Vec3& gyr, const Vec3& acc, const Vec3* mag) override;
  Quat q() const override { return q_; }

 private:
  // State.
  bool initialized_ = false;
  Quat q_ = Quat::Identity();
  Vec3 integral_bias_ = Vec3::Zero();  // b̂ of the integral term, rad/s
};

}  // namespace mimu::filters

#endif  // MIMU_FILTERS_MAHONY_H_
