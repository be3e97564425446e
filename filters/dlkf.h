// Dual linear Kalman filter with TRIAD (DLKF; Ligorio & Sabatini 2015 IEEE TBME 62:2033 and
// 2016 Micromachines 7:43; Fan et al. 2018 Section 2.4.1, Figure 4, Table 1: σ_g = 0.001 rad/s,
// σ_a = 0.2 g, σ_m = 0.2 a.u.; σ_g read as per sample at the paper's 100 Hz, see DlkfParams).
//
// Two 3-state linear KFs in the body frame, one on the gravity (up) vector g^b (unit g) and one
// on the geomagnetic field h^b (unit |m_ref|, "a.u."). Both vectors are fixed in the earth frame,
// so the gyro predicts them exactly:
//   x_k = Φ_k x_{k−1},  Φ_k = Exp(ω_k Δt)^T   (R of the body's rotation over the sample)
//   Q_k = Δt² σ_g² [x]_× [x]_×^T              (gyro white noise of σ_g rad/s)
// External acceleration a^b and magnetic disturbance d^b are first-order Gauss–Markov processes
// (a_k = c_a a_{k−1} + ε) whose prediction is subtracted from the measurement, the dynamic
// inclinometer's scheme:
//   y_a = acc/g − c_a â_{k−1} = g_k + v_a,   R_a = σ_a² I,   â_k = acc/g − ĝ_k
//   y_m = m/|m_ref| − c_m d̂_{k−1} = h_k + v_m, R_m = σ_m² I,  d̂_k = m/|m_ref| − ĥ_k
// The orientation is TRIAD (Eq. 1–4) of (ĝ, ĥ) with gravity dominant: roll and pitch come from ĝ
// alone, so they are decoupled from the magnetometer by construction. A rejected magnetometer
// sample (mag_rejection.h) is Eq. 10's infinite variance: the field KF only predicts.
// The gyro-bias low-pass (bias_lowpass.h) corrects the rate used in Φ.
#ifndef MIMU_FILTERS_DLKF_H_
#define MIMU_FILTERS_DLKF_H_

#include "core/params.h"
#include "filters/bias_lowpass.h"
#include "filters/filter_base.h"
#include "filters/mag_rejection.h"

namespace mimu::filters {

/// The defaults are preset "paper" (Table 1, σ_g per sample); BroadPreset() is preset "broad".
/// JSON keys: those of Visit().
struct DlkfParams {
  /// Gyroscope rate noise σ_g, rad/s (>= 0), default 0.1: Table 1's 0.001 read as the angle
  /// noise per sample of the paper's 100 Hz log (Q = 0.001² per sample = Δt² · 0.1²). Read as a
  /// rate (Q = Δt² · 0.001²) the field estimate turns with a time constant of about 45 s, where
  /// the paper's DLKF adopts a new field "within 10 s" (test D, Fig. 12c) to 5.72° and matches
  /// IECF in Table 4 (docs/tuning.md, "The paper's tests").
  double gyr_noise_rad_s = 0.1;
  /// Accelerometer measurement noise σ_a, g (> 0), default 0.2 (Table 1).
  double acc_noise_g = 0.2;
  /// Magnetometer measurement noise σ_m, a.u. = units of |m_ref| (> 0), default 0.2 (Table 1).
  double mag_noise_au = 0.2;
  /// Gauss–Markov coefficient c_a of the external acceleration, dimensionless in [0, 1),
  /// default 0.1: an acceleration is expected to decay within a few samples.
  double acc_markov_coeff = 0.1;
  /// Gauss–Markov coefficient c_m of the magnetic disturbance, dimensionless in [0, 1),
  /// default 0.1.
  double mag_markov_coeff = 0.1;
  /// Initial standard deviation of each component of ĝ (g) and ĥ (a.u.) (> 0), default 0.1.
  double initial_sigma = 0.1;
  /// Accelerometer samples with | |a|/g − 1 | above this are not used, dimensionless (>= 0),
  /// default 0 = never rejected (the paper's basic algorithm).
  double acc_rejection_threshold = 0.0;
  GyroBiasLowpassParams bias_lowpass;
  MagReferenceParams mag_reference;
  /// Off by default (the basic algorithm, as in the paper's tests B and C).
  MagRejectionParams mag_rejection;

  /// Preset "broad": σ_g = 0.03 rad/s, σ_a = 0.5 g, σ_m = 0.5 a.u., tuned on the BROAD trials:
  /// shorter accelerometer and magnetometer time constants than Table 1's (docs/tuning.md,
  /// "Filters").
  static DlkfParams BroadPreset() {
    DlkfParams p;
    p.gyr_noise_rad_s = 0.03;
    p.acc_noise_g = 0.5;
    p.mag_noise_au = 0.5;
    return p;
  }

  /// The field list (core/params_json.h): JSON keys, ranges, reading and writing.
  template <class V>
  void Visit(V& v) {
    v("gyr_noise_rad_s", &gyr_noise_rad_s, io::AtLeast(0.0));
    v("acc_noise_g", &acc_noise_g, io::AtLeast(internal::kMinSigma));
    v("mag_noise_au", &mag_noise_au, io::AtLeast(internal::kMinSigma));
    v("acc_markov_coeff", &acc_markov_coeff, io::ClosedOpen(0.0, 1.0));
    v("mag_markov_coeff", &mag_markov_coeff, io::ClosedOpen(0.0, 1.0));
    v("initial_sigma", &initial_sigma, io::AtLeast(internal::kMinSigma));
    internal::VisitSharedParams(v, this);
  }
};

class DlkfFilter final : public FilterBase<DlkfParams> {
 public:
  DlkfFilter(const DlkfParams& params, double dt);

  void Initialize(const Vec3& acc, const Vec3* mag) override;
  void Initialize(const Quat& q_es) override;
  void Update(const Vec3& gyr, const Vec3& acc, const Vec3* mag) override;
  Quat q() const override { return q_; }

  /// Current estimates (body frame): gravity (g), field (a.u.), external acceleration (g) and
  /// magnetic disturbance (a.u.).
  const Vec3& gravity() const { return g_; }
  const Vec3& field() const { return h_; }
  const Vec3& external_acceleration() const { return a_ext_; }
  const Vec3& magnetic_disturbance() const { return d_mag_; }

 private:
  void InitializeFromVectors(const Quat& q_es);

  // Derived coefficients.
  double q_scale_ = 0.0;  // Δt² σ_g²
  double r_acc_ = 0.0;    // σ_a²
  double r_mag_ = 0.0;    // σ_m²
  // State.
  bool initialized_ = false;
  Vec3 g_ = Vec3::UnitZ();
  Vec3 h_ = Vec3::UnitY();
  Mat3 P_g_ = Mat3::Identity();
  Mat3 P_h_ = Mat3::Identity();
  Vec3 a_ext_ = Vec3::Zero();
  Vec3 d_mag_ = Vec3::Zero();
  Quat q_ = Quat::Identity();
  // False after Initialize(q) until the first magnetometer sample fixes ĥ's dip and magnitude.
  bool field_dip_known_ = false;
};

}  // namespace mimu::filters

#endif  // MIMU_FILTERS_DLKF_H_
