// Magnetometer calibration from a log: hard iron b, soft iron A, the rotation R_imu_mag of the
// magnetometer axes to the IMU axes and the local field (magnitude F, dip), in the one model of
// the toolkit (core/types.h Calibration):
//
//   m_cal = R_imu_mag · A · (m_raw − b),   |A (m_raw − b)| = F in a homogeneous field.
//
// Ellipsoid fit. The raw readings of a magnetometer turned through many orientations lie on the
// ellipsoid (m − b)ᵀ AᵀA (m − b) = F². The norm alone determines b, AᵀA up to scale and so A
// up to a rotation on the left; here A is symmetric (the rotation is R_imu_mag's) and scaled to
// trace(A) = 3 (the smoother's convention, smoother/params.h SoftIronParams), since nothing in
// a log fixes the magnetometer's absolute gain: F is then the field magnitude in the input's
// unit after that normalisation. Fit types as MATLAB's magcal: identity (A = I: a sphere),
// diagonal, symmetric; "full" adds R_imu_mag and the dip from the inertial sensors (below).
//
// Start: the trimmed sphere fit (calib/mag_sphere.h) for identity, an axis-aligned algebraic
// quadric for diagonal, and the ellipsoid-specific algebraic fit of Li & Griffiths (2004, "Least
// squares ellipsoid specific fitting", Proc. GMAP, Eq. 7–12: the constraint 4J − I² = 1 makes
// every solution an ellipsoid) for symmetric and full. Refinement: Ceres on the relative norm
// residual (|A (m_i − b)| − F) / F₀ with a Cauchy loss, so disturbed readings do not bend it.
//
// Inertial-aided step (Kok & Schön 2016, "Magnetometer calibration using inertial sensors",
// IEEE Sensors J. 16(14), Eq. 8–9: the inclination constraint). While the sensor is still or
// slow, the accelerometer reads the up direction â_i; the angle between it and the calibrated
// field is 90° + dip whatever the orientation: â_iᵀ R A (m_i − b) / |A (m_i − b)| = −sin(dip).
// Added to the norm residuals it determines R_imu_mag (3) and the dip (1), which the norm
// cannot see.
#ifndef MIMU_CALIB_MAG_ELLIPSOID_H_
#define MIMU_CALIB_MAG_ELLIPSOID_H_

#include <string>
#include <vector>

#include "core/params.h"
#include "core/types.h"

namespace mimu::calib {

/// What the magnetometer fit estimates.
enum class MagFitType {
  kIdentity,   ///< b and F (A = I, R = I)
  kDiagonal,   ///< b, diagonal A, F
  kSymmetric,  ///< b, symmetric A, F (R = I)
  kFull,       ///< symmetric A plus R_imu_mag and the dip from the accelerometer
  kAuto,       ///< the richest of the above the data determine (the first not refused)
};
io::Choices<MagFitType> MagFitTypeChoices();
/// "identity", "diagonal", "symmetric", "full", "auto".
const char* MagFitTypeName(MagFitType type);

struct MagFitParams {
  /// Cauchy loss scale of the relative norm residual (|A(m − b)| − F)/F; default 0.02: five
  /// times the noise of a MEMS magnetometer (0.2 µT on 50 µT), so clean readings keep nearly
  /// full weight and a disturbance of several % of F is down-weighted.
  double norm_loss_scale = 0.02;
  /// Cauchy loss scale of the dip residual â·m̂ + sin(dip) (dimensionless ≈ rad); default
  /// 0.02 (≈ 1.1°: accelerometer and magnetometer noise plus slow motion's accelerations).
  double dip_loss_scale = 0.02;
  /// Refuse with fewer finite magnetometer readings than this; default 200 (the fit has up
  /// to 14 unknowns, and coverage needs many orientations).
  int min_samples = 200;
  /// At most this many readings enter the norm residuals (and as many the dip residuals),
  /// evenly strided; default 20000: the parameters' standard errors are then far below the
  /// targets, at a bounded cost (docs/tuning.md, Calibration: runtime).
  int max_samples = 20000;
  /// Smallest direction coverage (calib/mag_sphere.h DirectionCoverage: 1/3 uniform, 0 on one
  /// circle) of the calibrated field directions per fit type. More unknowns need more of the
  /// sphere: identity 0.05 (the sphere fit's), diagonal 0.08, symmetric and full 0.12.
  double min_coverage_identity = 0.05;
  double min_coverage_diagonal = 0.08;
  double min_coverage_symmetric = 0.12;
  /// Warn (fit determined, but weakly) when the coverage is below this multiple of the
  /// minimum; default 1.5.
  double weak_coverage_factor = 1.5;
  /// The full fit needs this many still or slow samples (default 100)...
  int min_dip_samples = 100;
  /// ...whose up directions (accelerometer) cover this much of the sphere (the same
  /// coverage measure; default 0.03: a few well-separated tilts; one attitude leaves the
  /// rotation about the vertical free).
  double min_gravity_coverage = 0.03;
  /// A sample is "still or slow" for the dip residual when its raw gyro norm is below this
  /// (rad/s, default 0.35 ≈ 20°/s, the paper's static/dynamic split) and its accelerometer
  /// norm within acc_norm_tolerance (m/s², default 0.3) of the median of such samples.
  double slow_gyr_max_rad_s = 0.35;
  double acc_norm_tolerance = 0.3;
  /// Refuse when the rotation axes of the moving samples (|ω| > slow_gyr_max_rad_s, weighted
  /// by |ω|²) have a second eigenvalue of their scatter below this (sum 1): rotation about
  /// one axis only, which leaves the ellipsoid's centre free along it; default 0.01.
  double min_second_axis = 0.01;
  /// Refuse when A's condition number (largest / smallest singular value) exceeds this;
  /// default 5 (a soft iron that strong means readings near saturation or a wrong model).
  double max_condition = 5.0;
  /// Warn when more than this fraction of the readings is down-weighted by the robust loss
  /// (much of the log magnetically disturbed); default 0.3.
  double max_downweighted_fraction = 0.3;
  /// Ceres iterations; default 50 (the algebraic start is close, so few are needed).
  int max_iterations = 50;

  template <class V>
  void Visit(V& v) {
    v("norm_loss_scale", &norm_loss_scale, io::Positive());
    v("dip_loss_scale", &dip_loss_scale, io::Positive());
    v("min_samples", &min_samples, io::AtLeast(20));
    v("max_samples", &max_samples, io::AtLeast(100));
    v("min_coverage_identity", &min_coverage_identity, io::Closed(0.0, 1.0 / 3.0));
    v("min_coverage_diagonal", &min_coverage_diagonal, io::Closed(0.0, 1.0 / 3.0));
    v("min_coverage_symmetric", &min_coverage_symmetric, io::Closed(0.0, 1.0 / 3.0));
    v("weak_coverage_factor", &weak_coverage_factor, io::AtLeast(1.0));
    v("min_dip_samples", &min_dip_samples, io::AtLeast(10));
    v("min_gravity_coverage", &min_gravity_coverage, io::Closed(0.0, 1.0 / 3.0));
    v("slow_gyr_max_rad_s", &slow_gyr_max_rad_s, io::Positive());
    v("acc_norm_tolerance", &acc_norm_tolerance, io::Positive());
    v("min_second_axis", &min_second_axis, io::Closed(0.0, 0.5));
    v("max_condition", &max_condition, io::AtLeast(1.0));
    v("max_downweighted_fraction", &max_downweighted_fraction, io::Closed(0.0, 1.0));
    v("max_iterations", &max_iterations, io::AtLeast(1));
  }
};

/// The fit and its diagnostics.
struct MagFit {
  MagFitType type = MagFitType::kIdentity;  ///< the type fitted (never kAuto)
  Vec3 hard_iron = Vec3::Zero();            ///< b, input unit
  Mat3 soft_iron = Mat3::Identity();        ///< A, symmetric, trace 3
  Quat q_imu_mag = Quat::Identity();        ///< R_imu_mag (identity unless type is full)
  double field_magnitude = 0.0;             ///< F, input unit (after trace(A) = 3)
  double dip_deg = 0.0;    ///< dip; full: estimated jointly; otherwise the median at still samples
  bool dip_known = false;  ///< false when the log has no still or slow samples

  // Diagnostics.
  int samples = 0;                  ///< finite readings
  int samples_used = 0;             ///< readings in the norm residuals (strided to max_samples)
  int dip_samples = 0;              ///< still or slow samples in the dip residuals (0 unless full)
  double norm_spread_before = 0.0;  ///< std/mean of |m_raw| over the used readings
  double norm_spread_after = 0.0;   ///< std/mean of |A (m − b)|
  double dip_spread_before_deg = 0.0;  ///< std of the per-sample dip, raw readings, deg
  double dip_spread_after_deg = 0.0;   ///< ... calibrated readings
  double residual_rms = 0.0;           ///< rms of (|A (m − b)| − F) / F over the used readings
  double downweighted_fraction = 0.0;  ///< readings with |residual| > norm_loss_scale
  double coverage = 0.0;               ///< of the calibrated directions A (m − b)
  double gravity_coverage = 0.0;       ///< of the still samples' up directions
  double second_axis = 0.0;            ///< see MagFitParams::min_second_axis (1 when no motion)
  double condition = 1.0;              ///< of A
  // Standard errors (white residuals, from J'J of the refined problem; 0 when not estimated).
  Vec3 hard_iron_std = Vec3::Zero();
  Mat3 soft_iron_std = Mat3::Zero();
  double field_magnitude_std = 0.0;
  /// Rotation-vector components of R_imu_mag. R_imu_mag is found relative to the calibrated
  /// accelerometer's axes (its static fit has a symmetric scale, so an accelerometer
  /// misalignment against the IMU frame passes into R_imu_mag), and this error leaves that out.
  Vec3 rotation_std_deg = Vec3::Zero();
  double dip_std_deg = 0.0;
  std::vector<std::string> warnings;  ///< determined, but weakly
  std::string ceres_brief_report;
};

/// Fits the magnetometer of a raw log. Throws mimu::Error with a one-line message naming what is
/// missing when the data cannot determine the fit asked for: no magnetometer, too few samples,
/// rotation about one axis only, coverage too low for the fit type, too few still samples for
/// "full", near-singular A, no convergence. `type` kAuto tries full, symmetric, diagonal and
/// identity in that order and returns the first that is not refused (a fall-back below
/// symmetric is noted in the warnings), refusing only when not even identity is determined.
MagFit FitMagnetometer(const ImuLog& raw, MagFitType type, const MagFitParams& params = {});

/// The same with the up direction known at every sample (sensor frame; non-finite where
/// unknown), e.g. the tilt of a smoother's solve: the dip residuals of "full" then use every
/// sample with a known up direction instead of the accelerometer's still or slow samples, so
/// a log without holds in several tilts can still determine R_imu_mag and the dip. Throws
/// mimu::Error when `up` does not have one entry per sample, otherwise as FitMagnetometer.
MagFit FitMagnetometerWithUp(const ImuLog& raw, const std::vector<Vec3>& up, MagFitType type,
                             const MagFitParams& params = {});

/// The Li & Griffiths (2004) ellipsoid-specific algebraic fit alone: b, A (symmetric, trace 3)
/// and F of (m − b)ᵀ AᵀA (m − b) = F². false when fewer than 10 points or the solution is not
/// an ellipsoid (cannot happen for exact data on one).
bool FitEllipsoidAlgebraic(const std::vector<Vec3>& points, Vec3* b, Mat3* A, double* F);

}  // namespace mimu::calib

#endif  // MIMU_CALIB_MAG_ELLIPSOID_H_
