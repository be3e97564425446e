// The local reference field and threshold-based magnetic-disturbance rejection (Fan, Li, Liu
// 2018, Section 2.2.1, Eq. 9–10, and Eq. 17 for the dip angle).
//
// MagReference holds the undisturbed field's magnitude |m_ref| (the unit of "a.u.": the paper's
// σ_m = 0.2 a.u. and the 0.05 a.u. magnitude threshold apply to m / |m_ref|) and dip angle, either
// given or estimated as the mean over the first seconds of the stream (the initial static,
// magnetically clean period every test of the paper starts with).
//
// MagRejection flags a sample as disturbed when its normalised magnitude leaves
// [1 − thr, 1 + thr] or (optionally) its dip angle (Eq. 17, from the filter's own inclination)
// differs from the reference by more than a threshold. The filter then uses no magnetometer
// correction for that sample (Eq. 9 with m_predicted, i.e. Eq. 10's infinite variance). Because
// the paper's test E shows threshold rejection letting through samples that dip briefly below the
// threshold (Discussion 5.1), samples are trusted again only after the field has been valid for a
// minimum dwell time.
#ifndef MIMU_FILTERS_MAG_REJECTION_H_
#define MIMU_FILTERS_MAG_REJECTION_H_

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "core/conventions.h"
#include "core/params.h"

namespace mimu::filters {

/// The undisturbed reference field (key "mag_reference" of a filter's JSON).
struct MagReferenceParams {
  /// Reference field magnitude in the log's magnetometer units (µT, or 1 for normalised logs),
  /// > 0; default unset (JSON null) = estimate from the first estimation_time_s seconds.
  std::optional<double> field_magnitude;
  /// Reference dip angle, deg, positive when the field points below the horizon (northern
  /// hemisphere); default unset (JSON null) = estimate from the first estimation_time_s.
  std::optional<double> dip_deg;
  /// Length of the initial period over which unknown reference values are averaged, s (>= 0),
  /// default 1: the clean static start every test of the paper has.
  double estimation_time_s = 1.0;

  /// The field list (core/params_json.h): JSON keys, ranges, reading and writing.
  template <class V>
  void Visit(V& v) {
    v("field_magnitude", &field_magnitude, io::Positive());
    v("dip_deg", &dip_deg, io::Open(-90.0, 90.0));
    v("estimation_time_s", &estimation_time_s, io::AtLeast(0.0));
  }
};

/// Threshold rejection (key "mag_rejection" of a filter's JSON). Defaults: threshold 0.05 a.u.
/// (the paper's test E), no dip test, no dwell (the paper's plain threshold method); `enabled`
/// defaults per filter (see each filter's Params).
struct MagRejectionParams {
  /// Switch for the whole rejection, default false.
  bool enabled = false;
  /// Maximum | |m| / |m_ref| − 1 |, a.u. (Eq. 9–10 magnitude threshold), default 0.05;
  /// <= 0 disables it.
  double magnitude_threshold = 0.05;
  /// Maximum |dip − dip_ref|, deg, default 0; <= 0 disables the dip test.
  double dip_threshold_deg = 0.0;
  /// Time the field must have been valid before samples are trusted again after a rejection, s
  /// (>= 0), default 0 = the plain threshold method (the paper's Discussion 5.1 proposes it).
  double dwell_s = 0.0;

  /// The field list (core/params_json.h): JSON keys, ranges, reading and writing.
  template <class V>
  void Visit(V& v) {
    v("enabled", &enabled);
    v("magnitude_threshold", &magnitude_threshold);
    v("dip_threshold_deg", &dip_threshold_deg);
    v("dwell_s", &dwell_s, io::AtLeast(0.0));
  }
};

/// Dip angle (rad) of a field vector given the up direction in the same frame (Eq. 17): the angle
/// of the field below the horizontal plane.
inline double DipAngle(const Vec3& mag, const Vec3& up_unit) {
  const double n = mag.norm();
  if (!(n > 0.0)) return 0.0;
  return std::asin(std::clamp(-up_unit.dot(mag) / n, -1.0, 1.0));
}

/// The undisturbed reference field, given or estimated from the stream's initial period.
class MagReference {
 public:
  MagReference() = default;
  MagReference(const MagReferenceParams& params, double dt);

  /// Feeds a magnetometer sample and the accelerometer sample (any scale) taken with it. Only
  /// samples within the estimation period change the estimate; the dip is measured against the
  /// accelerometer (the period is assumed static), not against a filter's estimate, so that a
  /// wrong initial orientation cannot bias the reference. A zero acc skips the dip.
  void Add(const Vec3& mag, const Vec3& acc) {
    if (frozen_) return;
    const double n = mag.norm();
    if (!(n > 0.0)) return;
    ++count_;
    sum_magnitude_ += n;
    if (!given_magnitude_) magnitude_ = sum_magnitude_ / count_;
    const double acc_norm = acc.norm();
    if (acc_norm > 0.0) {
      ++dip_count_;
      sum_dip_ += DipAngle(mag, acc / acc_norm);
      if (!given_dip_) dip_ = sum_dip_ / dip_count_;
    }
    elapsed_ += dt_;
    if (elapsed_ >= params_.estimation_time_s) frozen_ = true;
  }

  /// True once a magnitude is known (given, or at least one sample seen).
  bool known() const { return magnitude_ > 0.0; }
  /// True when the estimate is final (given, or the estimation period is over).
  bool final() const { return frozen_; }
  /// Reference magnitude in mag units (0 while unknown).
  double magnitude() const { return magnitude_; }
  /// Reference dip, rad.
  double dip() const { return dip_; }
  /// The reference field direction in ENU (unit): north and down by the dip.
  Vec3 DirectionEnu() const { return Vec3(0.0, std::cos(dip_), -std::sin(dip_)); }

 private:
  MagReferenceParams params_;
  double dt_ = 0.01;
  bool given_magnitude_ = false;
  bool given_dip_ = false;
  bool frozen_ = false;
  int count_ = 0;
  int dip_count_ = 0;
  double elapsed_ = 0.0;
  double sum_magnitude_ = 0.0;
  double sum_dip_ = 0.0;
  double magnitude_ = 0.0;
  double dip_ = 0.0;
};

/// Threshold rejection with dwell time (Eq. 9–10).
class MagRejection {
 public:
  MagRejection() = default;
  MagRejection(const MagRejectionParams& params, double dt);

  /// Returns true when the sample must not be used. `up_unit` is the filter's current up
  /// direction in the sensor frame (for the dip test). While the reference is not final every
  /// sample is trusted (it is the clean initial period by assumption).
  bool Reject(const Vec3& mag, const Vec3& up_unit, const MagReference& ref) {
    if (!params_.enabled || !ref.final() || !ref.known()) return false;
    bool disturbed = false;
    if (params_.magnitude_threshold > 0.0) {
      disturbed = std::abs(mag.norm() / ref.magnitude() - 1.0) > params_.magnitude_threshold;
    }
    if (!disturbed && dip_threshold_rad_ > 0.0) {
      disturbed = std::abs(DipAngle(mag, up_unit) - ref.dip()) > dip_threshold_rad_;
    }
    if (disturbed) {
      valid_time_ = 0.0;
      return true;
    }
    valid_time_ += dt_;
    return valid_time_ < params_.dwell_s;
  }

  const MagRejectionParams& params() const { return params_; }

 private:
  MagRejectionParams params_;
  double dt_ = 0.01;
  double dip_threshold_rad_ = 0.0;
  // Time the field has been valid since the last disturbed sample; starts "long ago".
  double valid_time_ = std::numeric_limits<double>::infinity();
};

}  // namespace mimu::filters

#endif  // MIMU_FILTERS_MAG_REJECTION_H_
