// Madgwick's gradient-descent MARG filter (GDA; Madgwick, Harrison, Vaidyanathan 2011,
// "Estimation of IMU and MARG orientation using a gradient descent algorithm", ICORR; Fan et al.
// 2018 Section 2.4.3, Table 1: β = 0.1).
//
// Implemented from the 2011 paper, not from the widely copied C code: the paper's objective for
// the field is f_b = R̂^T b − m̂ with b = [0, b_x, 0, b_z], b_x = |h_horizontal|, b_z = h_z,
// h = R̂ m̂ (Eq. 45–46), and its formulas carry the factor 2 as 2b_x(½ − q_2² − q_3²) + ....
// The C code stores b_x and b_z in variables named _2bx/_2bz and then multiplies them into the
// same formulas, so its reference field is half the measured one (BROAD dataset issue #1). Here
// the reference has the measured field's length, so f_b = 0 at the true orientation (tested).
//
// The algorithm runs in its own earth frame (x magnetic north, z up, y west: NWU, Madgwick's
// b = [b_x, 0, b_z]) and the interface converts: q_ES(ENU) = q_ENU_NWU ⊗ q_NWU_S with
// q_ENU_NWU a +90° yaw. The update follows the paper's Eq. 42–44 (q̇ = q̇_ω − β ∇f/|∇f|) with
// two changes that keep the toolkit's sequence convention: the gyro part is integrated exactly
// (q_{k−1} ⊗ Exp(ω_k Δt), the same step as core IntegrateGyroStep, instead of Euler), and the
// gradient is evaluated at that prediction so that sample k's acc/mag are compared with q_k.
// The gyro-bias low-pass (bias_lowpass.h) replaces the paper's ζ bias-drift term, as in Fan et
// al. 2018 Section 3.
#ifndef MIMU_FILTERS_GDA_H_
#define MIMU_FILTERS_GDA_H_

#include <Eigen/Core>

#include "core/params.h"
#include "filters/bias_lowpass.h"
#include "filters/filter_base.h"
#include "filters/mag_rejection.h"

namespace mimu::filters {

/// The defaults are preset "paper" (Table 1); BroadPreset() is preset "broad". JSON keys: those
/// of Visit().
struct GdaParams {
  /// Gradient step β, rad/s (>= 0), default 0.1 (Table 1): Madgwick 2011 Eq. 50, the magnitude
  /// of the gyro measurement error it can correct.
  double beta = 0.1;
  /// Accelerometer samples with | |a|/g − 1 | above this are not used, dimensionless (>= 0),
  /// default 0 = never rejected (the paper's basic algorithm).
  double acc_rejection_threshold = 0.0;
  GyroBiasLowpassParams bias_lowpass;
  MagReferenceParams mag_reference;
  /// Off by default (the basic algorithm, as in the paper's tests B and C).
  MagRejectionParams mag_rejection;

  /// Preset "broad": β = 0.03 and magnitude rejection at 0.05 a.u., tuned on the BROAD trials
  /// for their fast motion and magnetic disturbances (docs/tuning.md, "Filters").
  static GdaParams BroadPreset() {
    GdaParams p;
    p.beta = 0.03;
    p.mag_rejection.enabled = true;
    return p;
  }

  /// The field list (core/params_json.h): JSON keys, ranges, reading and writing.
  template <class V>
  void Visit(V& v) {
    v("beta", &beta, io::AtLeast(0.0));
    internal::VisitSharedParams(v, this);
  }
};

class GdaFilter final : public FilterBase<GdaParams> {
 public:
  GdaFilter(const GdaParams& params, double dt);

  void Initialize(const Vec3& acc, const Vec3* mag) override;
  void Initialize(const Quat& q_es) override;
  void Update(const Vec3& gyr, const Vec3& acc, const Vec3* mag) override;
  Quat q() const override;

  /// The paper's stacked objective [f_g; f_b] (Madgwick 2011 Eq. 25 and 29 with the field
  /// reference of Eq. 45–46) at orientation q_ES for one acc/mag sample (normalised inside).
  /// Zero at the true orientation of noise-free data; exposed for tests.
  static Eigen::Matrix<double, 6, 1> Objective(const Quat& q_es, const Vec3& acc, const Vec3& mag);

 private:
  // State: q_NWU_S (Madgwick's earth frame).
  bool initialized_ = false;
  Quat q_nwu_ = Quat::Identity();
};

}  // namespace mimu::filters

#endif  // MIMU_FILTERS_GDA_H_
