// Accelerometer bias and scale from the static poses of a log (imu_tk style, Tedaldi et al.
// 2014, "A robust and easy to implement method for IMU calibration without external
// equipments", ICRA, Section IV-A): at rest the specific force has magnitude g in every pose,
// so the mean readings of the static intervals lie on the ellipsoid |A_a (a − b_a)| = g. The
// fit is the magnetometer's algebraic ellipsoid (mag_ellipsoid.h, Li & Griffiths 2004) on the
// interval means, with the scale fixed by g (which, unlike the magnetic field, is known). It
// gives the symmetric part of the correction; the accelerometer's misalignment (a rotation) is
// what defines the IMU axes and is not observable here.
#ifndef MIMU_CALIB_ACC_STATIC_H_
#define MIMU_CALIB_ACC_STATIC_H_

#include <string>

#include "calib/static_intervals.h"
#include "core/params.h"
#include "core/signal.h"
#include "core/types.h"

namespace mimu::calib {

struct AccStaticParams {
  /// No fit with fewer static poses than this; default 12 (9 unknowns, with margin).
  int min_poses = 12;
  /// ...or with the poses' up directions covering less of the sphere (DirectionCoverage,
  /// 1/3 uniform); default 0.1: the poses must point up, down and sideways.
  double min_coverage = 0.1;

  template <class V>
  void Visit(V& v) {
    v("min_poses", &min_poses, io::AtLeast(10));
    v("min_coverage", &min_coverage, io::Closed(0.0, 1.0 / 3.0));
  }
};

struct AccStaticFit {
  bool ok = false;
  std::string why_not;            ///< when !ok: what was missing
  Vec3 bias = Vec3::Zero();       ///< b_a, m/s²
  Mat3 scale = Mat3::Identity();  ///< A_a, symmetric
  int poses = 0;
  double coverage = 0.0;    ///< of the poses' up directions
  double rms_before = 0.0;  ///< rms of |a| − g over the pose means, m/s²
  double rms_after = 0.0;   ///< rms of |A_a (a − b_a)| − g, m/s²
};

/// Fits on the static intervals that `detection` finds in `raw`. Never throws on data: ok is
/// false (with why_not) when there are too few poses or too little coverage.
AccStaticFit FitAccelerometerStatic(const ImuLog& raw, const StaticPoseParams& poses,
                                    const AccStaticParams& params = {});

}  // namespace mimu::calib

#endif  // MIMU_CALIB_ACC_STATIC_H_
