// Self-calibration of the smoother: whether the log it smooths was calibrated (magnetometer,
// gyro scale), and if not, its calibration from the log itself, with the calibration tool's
// model and fits (calib/mag_ellipsoid.h: m_cal = R_imu_mag · A · (m_raw − b); calib/gyro_scale.h).
//
// Decision (held-out evidence): the log is cut into blocks of block_s seconds, alternately in
// two folds; an ellipsoid (Li & Griffiths 2004, calib::FitEllipsoidAlgebraic) fitted on one fold
// is applied to the other, and the robust spread of the field magnitude there (the median of
// |F/F_block − 1| about each block's median F_block, so a disturbed region the log stays in
// for a block does not count) is compared before and after. A calibrated magnetometer's
// magnitude varies with noise and with the field's own inhomogeneity, which no constant
// ellipsoid removes; an uncalibrated one's with orientation, which the other fold's ellipsoid
// predicts. Neither removes the magnetometer's white noise, which is estimated from the
// magnitude's second differences within each block (median |F_{k+1} − 2F_k + F_{k−1}| / √6 in
// the same units: a signal that moves little from sample to sample hardly enters them). The log
// counts as uncalibrated when the spread beyond that noise (in quadrature) falls to at most
// max_spread_ratio, and as not needing calibration when the spread before is within √2 of the
// noise (nothing beyond noise to explain). Raw simulated A seed 5, a calibration error about the
// size of the noise: 0.0053 → 0.0030 at noise 0.0026, a ratio of 0.57 but 0.32 beyond noise.
//
// Calibration (only then): a 6-axis smoothing pass gives the tilt at every sample (the
// heading-only magnetometer never moves roll and pitch, so this is the tilt the final solve
// has too); calib::FitMagnetometerWithUp with the type "auto" then fits hard iron, soft iron,
// R_imu_mag and the dip (norm and dip residuals, robust loss), falling back to poorer types when
// the log does not determine the richer ones; the readings are corrected with it before the
// smoothing proper, which (like the 6-axis pass) then also estimates the accelerometer bias.
//
// Gyro scale (first, since the 6-axis pass integrates the gyro): calib::FitGyroScale from the
// rotations between the log's static poses (the up direction at rest must follow the gyro's
// integral, Tedaldi et al. 2014), with the accelerometer fitted on the same poses. The log's gyro
// is corrected with the fitted scale when the log determines it (enough rotations between poses),
// the fit explains most of the poses' up mismatch, and that mismatch is material; otherwise the
// readings are kept and the report says why. Most logs do not rest between enough rotations ("not
// tested"); a calibration routine's do.
#ifndef MIMU_SMOOTHER_SELF_CALIBRATION_H_
#define MIMU_SMOOTHER_SELF_CALIBRATION_H_

#include <optional>
#include <string>

#include "calib/gyro_scale.h"
#include "calib/mag_ellipsoid.h"
#include "calib/static_intervals.h"
#include "core/params.h"
#include "core/types.h"

namespace mimu::smoother {

enum class SelfCalibrationMode {
  kOff,   ///< "off": smooth the readings as given
  kAuto,  ///< "auto": calibrate when the held-out evidence says the log is uncalibrated
};
const io::Choices<SelfCalibrationMode>& SelfCalibrationModeChoices();

/// The gyro-scale part of the self-calibration.
struct GyroScaleSelfCalibrationParams {
  /// Test the gyro scale at all (default true).
  bool test = true;
  /// Applied when the fitted scale leaves at most this fraction of the poses' rms up mismatch
  /// (default 0.5: it explains most of it)...
  double max_rms_ratio = 0.5;
  /// ...and that mismatch was at least this, deg (default 0.25). A gyro calibrated to 0.1 %
  /// and 0.1° leaves 0.06–0.16° on the simulated calibration routine (seeds 1–5, accelerometer
  /// calibrated on the poses), and is kept as it is (issue 15: calibrated logs unchanged); a
  /// 1 % / 0.25° gyro leaves 0.29–0.37° and is corrected (docs/tuning.md).
  double min_mismatch_deg = 0.25;
  /// The log's static poses (the calibration tool's detector and trim).
  calib::StaticPoseParams static_poses;
  /// The calibration tool's fit (at least 9 rotations between poses, turns over 20°).
  calib::GyroScaleParams fit;

  template <class V>
  void Visit(V& v) {
    v("test", &test);
    v("max_rms_ratio", &max_rms_ratio, io::OpenClosed(0.0, 1.0));
    v("min_mismatch_deg", &min_mismatch_deg, io::AtLeast(0.0));
    v.Section("static_poses", &static_poses);
    v.Section("fit", &fit);
  }
};

/// The gyro-scale decision and its evidence (the summary JSON's self_calibration.gyro_scale).
struct GyroScaleReport {
  /// "off" (not tested: switched off), "not tested" (the log does not determine it: no static
  /// interval, or too few rotations between poses; `reason` says which), "not needed", or
  /// "applied" (the log's gyro corrected as S ω before everything else).
  std::string decision = "off";
  std::string reason;
  int rotations = 0;              ///< rotations between static poses used by the fit
  double rms_before_deg = 0.0;    ///< the poses' up mismatch with the gyro as given
  double rms_after_deg = 0.0;     ///< ... with the fitted scale
  Mat3 scale = Mat3::Identity();  ///< S fitted (set when fitted)

  template <class V>
  void Visit(V& v) {
    v("decision", &decision);
    v("reason", &reason);
    v("rotations", &rotations);
    v("rms_before_deg", &rms_before_deg);
    v("rms_after_deg", &rms_after_deg);
    v("scale", &scale);
  }
};

struct SelfCalibrationParams {
  SelfCalibrationMode mode = SelfCalibrationMode::kAuto;
  /// Block length of the two held-out folds, s (default 10: several orientations per block in
  /// hand-held motion, and many blocks per log).
  double block_s = 10.0;
  /// Uncalibrated when the held-out robust magnitude spread beyond the noise after the other
  /// fold's ellipsoid is at most this fraction of before (default 0.5: a calibration error
  /// explains most of it).
  double max_spread_ratio = 0.5;
  /// For a log found uncalibrated, the accelerometer bias is estimated jointly too (in the
  /// 6-axis pass and the smoothing), with this zero-mean prior std, m/s² (default 0.1 ≈ 10 mg,
  /// a MEMS accelerometer's offset before calibration; null: not), unless
  /// accelerometer.bias_prior_sigma is set. Its bias tilts the up direction of the dip residuals
  /// and the estimate by |b_a| / g.
  std::optional<double> acc_bias_prior_sigma = 0.1;
  /// The calibration tool's fit (`mimu params calibrate` magnetometer.*), with the direction
  /// coverage minimums of every type and the full fit's gravity coverage minimum at 0 (the
  /// tool's: 0.05, 0.08, 0.12 and 0.03). The tool's minimums protect a calibration meant for
  /// other logs; this one serves only the log it comes from, which the held-out test has just
  /// shown an ellipsoid to explain, and the tilt known at every sample lets the dip residuals
  /// constrain A and R_imu_mag from every attitude the log passes through. Rotation about one
  /// axis only (min_second_axis) and a near-singular A (max_condition) are still refused. Raw
  /// simulated A seeds 3, 4 and 5 (direction coverage 0.063, 0.022, 0.026; gravity coverage of
  /// 4 and 5 below 0.03): 2.80 → 0.19°, 8.94 → 0.20°, 2.57 → 0.20° (docs/tuning.md).
  calib::MagFitParams fit = [] {
    calib::MagFitParams f;
    f.min_coverage_identity = 0.0;
    f.min_coverage_diagonal = 0.0;
    f.min_coverage_symmetric = 0.0;
    f.min_gravity_coverage = 0.0;
    return f;
  }();
  GyroScaleSelfCalibrationParams gyro_scale;

  template <class V>
  void Visit(V& v) {
    v.OneOf("mode", SelfCalibrationModeChoices(), &mode);
    v("block_s", &block_s, io::Positive());
    v("max_spread_ratio", &max_spread_ratio, io::OpenClosed(0.0, 1.0));
    v("acc_bias_prior_sigma", &acc_bias_prior_sigma, io::Positive());
    v.Section("fit", &fit);
    v.Section("gyro_scale", &gyro_scale);
  }
};

/// The decision and its evidence (the summary JSON's "self_calibration").
struct SelfCalibrationReport {
  /// "off" (mode off or no magnetometer), "not needed", "not tested" (the held-out test could
  /// not be made: a log shorter than two blocks, or no ellipsoid fits a fold; `reason` says
  /// which), "applied", or "refused" (uncalibrated, but the fit was refused: the readings are
  /// used as given; `reason` says why).
  std::string decision = "off";
  std::string reason;
  double spread_before = 0.0;  ///< held-out robust magnitude spread, readings as given
  double spread_after = 0.0;   ///< ... after the other fold's ellipsoid
  double noise_spread = 0.0;   ///< the part of either that is white noise (second differences)
  std::string fit_type;        ///< calib::MagFitTypeName of the fit applied
  Vec3 hard_iron = Vec3::Zero();
  Mat3 soft_iron = Mat3::Identity();
  std::optional<Quat> q_imu_mag;  ///< R_imu_mag (set when applied)
  double field_magnitude = 0.0;
  double dip_deg = 0.0;
  double coverage = 0.0;           ///< of the calibrated field directions
  double norm_spread_after = 0.0;  ///< std/mean of the calibrated magnitude (the fit's)
  Vec3 hard_iron_std = Vec3::Zero();
  Vec3 rotation_std_deg = Vec3::Zero();
  std::string warnings;             ///< the fit's warnings, "; "-separated
  bool acc_bias_estimated = false;  ///< acc_bias_prior_sigma applied (the summary's acc_bias)
  GyroScaleReport gyro_scale;       ///< the gyro scale's decision (made first)

  template <class V>
  void Visit(V& v) {
    v("decision", &decision);
    v("reason", &reason);
    v("heldout_spread_before", &spread_before);
    v("heldout_spread_after", &spread_after);
    v("heldout_noise_spread", &noise_spread);
    v("fit_type", &fit_type);
    v("hard_iron", &hard_iron);
    v("soft_iron", &soft_iron);
    v("rotation_to_imu_wxyz", &q_imu_mag);
    v("field_magnitude", &field_magnitude);
    v("dip_deg", &dip_deg);
    v("coverage", &coverage);
    v("norm_spread_after", &norm_spread_after);
    v("hard_iron_std", &hard_iron_std);
    v("rotation_std_deg", &rotation_std_deg);
    v("warnings", &warnings);
    v("acc_bias_estimated", &acc_bias_estimated);
    v.Section("gyro_scale", &gyro_scale);
  }
};

/// The held-out test alone: sets spread_before, spread_after, noise_spread; returns true when the
/// log looks uncalibrated, else false with `decision` ("not needed", or "not tested" when the test
/// cannot be made) and `reason` set.
bool LooksUncalibrated(const ImuLog& log, const SelfCalibrationParams& p,
                       SelfCalibrationReport* report);

/// The gyro-scale decision alone: fills `report` and returns S when it is to be applied
/// (GyroScaleSelfCalibrationParams).
std::optional<Mat3> DecideGyroScale(const ImuLog& log, const GyroScaleSelfCalibrationParams& p,
                                    GyroScaleReport* report);

}  // namespace mimu::smoother

#endif  // MIMU_SMOOTHER_SELF_CALIBRATION_H_
