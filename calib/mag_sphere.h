// Hard-iron offset of a magnetometer from the magnitude of its readings alone: a sphere fit.
//
// In a homogeneous field a magnetometer with a hard-iron offset b (and no soft iron) reads
// m = R^T h + b, so |m − b| = |h| whatever the orientation: the readings lie on a sphere of
// radius |h| centred at b. The fit needs no orientation, only readings whose directions cover
// the sphere well enough to locate its centre (a single rotation axis leaves the centre free
// along that axis). Readings inside a disturbance (another magnitude) are trimmed out.
//
// Method: the algebraic fit |m|² = 2 m·c + d (linear in c and d = r² − |c|²) as the start, then
// Gauss-Newton on the geometric residuals |m_i − c| − r, then repeated with the readings
// whose residual exceeds a tolerance left out (4x, 2x, then 1x trim_rel · r), until the kept
// set stops changing.
#ifndef MIMU_CALIB_MAG_SPHERE_H_
#define MIMU_CALIB_MAG_SPHERE_H_

#include <vector>

#include "core/types.h"

namespace mimu::calib {

struct SphereFitParams {
  /// Readings whose geometric residual exceeds this fraction of the radius are trimmed
  /// (default 0.05: well above noise, well below a disturbance the smoother would reject).
  double trim_rel = 0.05;
  /// No fit unless the smallest eigenvalue of the covariance of the kept readings' directions
  /// (unit vectors from the centre) reaches this (1/3 for uniform coverage of the sphere, 0
  /// when the readings lie on one circle, as in rotation about a single axis, which leaves the
  /// centre free along that axis; default 0.05).
  double min_coverage = 0.05;
  /// No fit with fewer kept readings than this (default 20)...
  int min_points = 20;
  /// ...or than this fraction of the finite readings (default 0.5): when most readings are
  /// trimmed, the sphere found may be a disturbance's, not the sensor's.
  double min_kept_fraction = 0.5;
};

struct SphereFit {
  /// false: too few readings (min_points, min_kept_fraction), too little coverage, or no
  /// convergence; then the counts below may be 0 (the fit stopped before computing them).
  bool ok = false;
  Vec3 center = Vec3::Zero();  ///< the hard iron, in the readings' unit
  double radius = 0.0;         ///< the field magnitude
  double rms_residual = 0.0;   ///< over the kept readings
  double coverage = 0.0;       ///< smallest eigenvalue of the direction scatter (see above)
  int kept = 0;                ///< readings kept after trimming
  /// Readings within trim_rel of the sphere centred at zero with their median magnitude as
  /// radius: the "already calibrated" model. When it holds about as many readings as the fit,
  /// an off-centre fit is more likely a compromise between a clean and a disturbed part of the
  /// log than a hard iron.
  int kept_at_zero = 0;
  int finite = 0;  ///< finite readings
};

/// How well unit directions cover the sphere: the smallest eigenvalue of their covariance,
/// 1/3 for uniform coverage, 0 when they all lie on one circle (rotation about a single axis)
/// and for fewer than two directions.
double DirectionCoverage(const std::vector<Vec3>& unit_directions);

/// Fits a sphere to `points` (e.g. magnetometer samples). Non-finite points are ignored.
SphereFit FitSphere(const std::vector<Vec3>& points, const SphereFitParams& params = {});

/// The sphere fit with the radius known (the field magnitude, e.g. from another stretch of the
/// same log: the earth field does not change when a magnet is attached to the sensor), from a
/// start centre (e.g. the gyro-aided estimate, calib/hard_iron_segments.h): Gauss-Newton on
/// |m_i − c| − radius over c alone, trimmed as FitSphere. With the radius fixed a cap of
/// directions determines the centre (along its mean direction directly, across it through the
/// curvature), so the coverage is reported, not required; `center_std` (may be null) gets the
/// standard error per axis (white residuals), from which the caller decides. ok false: fewer
/// kept readings than min_points or min_kept_fraction, or a singular normal matrix.
SphereFit FitSphereKnownRadius(const std::vector<Vec3>& points, double radius, const Vec3& start,
                               const SphereFitParams& params, Vec3* center_std);

/// Hard iron with the orientations known (e.g. from optical motion capture): the linear least
/// squares of m_k = R_kᵀ h_E + b over the pairs given, 6 unknowns, the earth-frame field h_E and
/// the sensor-frame offset b (R_k the matrix of q_ES at sample k, core/conventions.h). Unlike
/// the sphere fit it uses the field's direction, so it separates b from h_E as soon as the
/// orientations are not all alike; it does not trim, so select clean samples.
/// The normal matrix' smallest eigenvalue over its largest below which the orientations are too
/// alike to tell b from h_E. For turns of ±φ about each of three orthogonal axes it is
/// c/(3 − c) with c = 1 − cos φ, so 1e-3 takes about ±4.4°; one orientation, or rotation about a
/// single axis, gives 0.
inline constexpr double kMinOrientedConditioning = 1e-3;

struct OrientedHardIronFit {
  /// false: fewer than 10 pairs, or conditioning below kMinOrientedConditioning.
  bool ok = false;
  Vec3 hard_iron = Vec3::Zero();      ///< b, in the readings' unit
  Vec3 hard_iron_std = Vec3::Zero();  ///< standard error of b per axis (white residuals)
  Vec3 field_earth = Vec3::Zero();    ///< h_E
  double rms_residual = 0.0;          ///< |m_k − R_kᵀ h_E − b|, rms over the pairs
  double conditioning = 0.0;          ///< smallest / largest eigenvalue of the normal matrix
  int used = 0;                       ///< pairs with a finite reading and orientation
};

/// Pairs with a non-finite reading or orientation are skipped. Throws mimu::Error when the
/// sizes differ or a finite orientation is not a unit quaternion (|‖q‖ − 1| > 1e-3).
OrientedHardIronFit FitHardIronWithOrientation(const std::vector<Quat>& q_ES,
                                               const std::vector<Vec3>& mag);

}  // namespace mimu::calib

#endif  // MIMU_CALIB_MAG_SPHERE_H_
