// Improved explicit complementary filter (IECF; Madgwick's revised AHRS from his thesis 2014,
// the x-IMU / x-io Fusion algorithm; Fan et al. 2018 Section 2.4.4, Eq. 14–16, Table 1: K = 0.5)
// and its 6-axis variant IECF6 (Section 2.4.5).
//
//   q̇ = ½ q ⊗ (ω + K e),   e = e_a + e_m                            (15), (16)
//   e_a = â × v̂_up,         v̂_up = R̂^T e_z   (measured vs predicted up)
//   e_m = ê_E × v̂_east,     ê_E = (m × â)/|m × â|,  v̂_east = R̂^T e_x
//
// The magnetometer enters only through the virtual east vector (Section 2.1.2: east = up × ... is
// horizontal by construction), so in equilibrium e_m is parallel to the up axis and only corrects
// heading: roll and pitch are decoupled from the magnetometer. In ENU the measured east is
// m × a (the field's horizontal part points north; north × up = east). Option
// east_from_estimated_gravity uses the filter's own up estimate instead of the measured a in
// ê_E (x-io Fusion ≥ 1.0), which keeps the decoupling exact even under external acceleration.
//
// Fast initialisation (thesis / Fusion): the gain starts at initial_gain and ramps linearly down
// to K over initialisation_period_s. Magnetic rejection: samples whose normalised magnitude leaves
// the valid range are ignored (mag_rejection.h, enabled by default for this filter). Gyro bias:
// the low-pass of bias_lowpass.h.
//
// Sequence convention: q_k = (q_{k−1} ⊗ Exp(ω_k Δt)) ⊗ Exp(K e_k Δt), with e_k evaluated at the
// gyro prediction so sample k's acc/mag are compared with q_k.
#ifndef MIMU_FILTERS_IECF_H_
#define MIMU_FILTERS_IECF_H_

#include "core/params.h"
#include "filters/bias_lowpass.h"
#include "filters/filter_base.h"
#include "filters/mag_rejection.h"

namespace mimu::filters {

/// The defaults are preset "paper" (Table 1: K = 0.5, fast initialisation, magnetic rejection
/// by magnitude range 0.05 a.u.) for method iecf; method iecf6 is the same with
/// use_magnetometer = false. BroadPreset() is preset "broad". JSON keys: those of Visit().
struct IecfParams {
  /// Algorithm gain K of Eq. 15, rad/s per unit vector error (>= 0), default 0.5 (Table 1).
  double gain = 0.5;
  /// Gain at start for fast initialisation, rad/s per unit error (>= 0), default 10 (x-io
  /// Fusion's INITIAL_GAIN): large, so that the first seconds correct the initial orientation.
  double initial_gain = 10.0;
  /// Time over which the gain ramps linearly from initial_gain down to gain, s (>= 0), default
  /// 3 (Fusion). The ramp runs after Initialize(acc, mag); Initialize(q) starts at `gain`.
  double initialisation_period_s = 3.0;
  /// Default true; false = IECF6 (Section 2.4.5): the magnetometer is ignored after
  /// initialisation, so no magnetic disturbance can reach the heading.
  bool use_magnetometer = true;
  /// Virtual east from the estimated up direction instead of the measured acceleration, default
  /// false (the paper's IECF); true keeps heading decoupled under external acceleration.
  bool east_from_estimated_gravity = false;
  /// Accelerometer samples with | |a|/g − 1 | above this are not used, dimensionless (>= 0),
  /// default 0 = never rejected (the paper's basic algorithm).
  double acc_rejection_threshold = 0.0;
  GyroBiasLowpassParams bias_lowpass;
  MagReferenceParams mag_reference;
  /// On by default: the IECF's magnetic distortion rejection (Section 2.4.4, item 4).
  MagRejectionParams mag_rejection = DefaultMagRejection();

  /// Preset "broad": K = 0.05, rejection threshold 0.1 a.u. with a 0.3 s dwell, tuned on the
  /// BROAD trials, whose strong translational accelerations a large K lets into the attitude
  /// (docs/tuning.md, "Filters").
  static IecfParams BroadPreset() {
    IecfParams p;
    p.gain = 0.05;
    p.mag_rejection.magnitude_threshold = 0.1;
    p.mag_rejection.dwell_s = 0.3;
    return p;
  }

  static MagRejectionParams DefaultMagRejection() {
    MagRejectionParams p;
    p.enabled = true;
    return p;
  }

  /// The field list (core/params_json.h): JSON keys, ranges, reading and writing.
  template <class V>
  void Visit(V& v) {
    v("gain", &gain, io::AtLeast(0.0));
    v("initial_gain", &initial_gain, io::AtLeast(0.0));
    v("initialisation_period_s", &initialisation_period_s, io::AtLeast(0.0));
    v("use_magnetometer", &use_magnetometer);
    v("east_from_estimated_gravity", &east_from_estimated_gravity);
    internal::VisitSharedParams(v, this);
  }
};

class IecfFilter final : public FilterBase<IecfParams> {
 public:
  IecfFilter(const IecfParams& params, double dt);

  /// Uses mag (when given) for the initial heading even in the 6-axis variant, then starts the
  /// fast-initialisation ramp.
  void Initialize(const Vec3& acc, const Vec3* mag) override;
  void Initialize(const Quat& q_es) override;
  void Update(const Vec3& gyr, const Vec3& acc, const Vec3* mag) override;
  Quat q() const override { return q_; }

  /// The gain in use (ramping during initialisation).
  double current_gain() const { return gain_; }

 private:
  // Derived: gain decrement per sample during the ramp.
  double ramp_step_ = 0.0;
  // State.
  bool initialized_ = false;
  Quat q_ = Quat::Identity();
  double gain_ = 0.5;
};

}  // namespace mimu::filters

#endif  // MIMU_FILTERS_IECF_H_
