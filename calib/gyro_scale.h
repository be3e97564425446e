// Gyroscope scale and misalignment from the rotations between static poses (imu_tk style,
// Tedaldi et al. 2014, ICRA, Section IV-B): between two static intervals the gyro, corrected as
// S (ω_raw − b), integrates to the rotation ΔR(S) = Π Exp(S (ω_k − b) Δt_k) (the integration
// convention of core/conventions.h), and the up direction measured by the accelerometer at
// rest must follow it: u_after = ΔR(S)ᵀ u_before. Each pair of poses gives two equations (the
// rotation about the vertical is not seen); S has nine unknowns, fitted with Ceres over all
// pairs. The bias b comes from the static intervals first (gyro_bias.h).
#ifndef MIMU_CALIB_GYRO_SCALE_H_
#define MIMU_CALIB_GYRO_SCALE_H_

#include <string>

#include "calib/static_intervals.h"
#include "core/params.h"
#include "core/signal.h"
#include "core/types.h"

namespace mimu::calib {

struct GyroScaleParams {
  /// No fit with fewer rotations between static poses than this; default 9 (two equations
  /// each for nine unknowns, with margin).
  int min_rotations = 9;
  /// A pair counts as a rotation when the up direction turned by more than this, deg;
  /// default 20 (smaller turns say little about the scale).
  double min_turn_deg = 20.0;
  /// Ceres iterations; default 50 (the start, identity scale, is close for MEMS gyros).
  int max_iterations = 50;

  template <class V>
  void Visit(V& v) {
    v("min_rotations", &min_rotations, io::AtLeast(5));
    v("min_turn_deg", &min_turn_deg, io::Positive());
    v("max_iterations", &max_iterations, io::AtLeast(1));
  }
};

struct GyroScaleFit {
  bool ok = false;
  std::string why_not;            ///< when !ok
  Mat3 scale = Mat3::Identity();  ///< S: gyr_cal = S (gyr_raw − bias)
  int rotations = 0;              ///< pairs of poses used
  double rms_before_deg = 0.0;    ///< up-direction mismatch with S = I, rms over the pairs
  double rms_after_deg = 0.0;     ///< ... with the fitted S
};

/// `acc` is the (calibrated) accelerometer of `raw`'s samples; `bias` the gyro bias. Never
/// throws on data: ok false with why_not when the log has too few rotations between poses.
GyroScaleFit FitGyroScale(const ImuLog& raw, const MatX3& acc, const Vec3& bias,
                          const StaticPoseParams& static_poses, const GyroScaleParams& params = {});

}  // namespace mimu::calib

#endif  // MIMU_CALIB_GYRO_SCALE_H_
