// Preintegration of IMU samples between two smoother knots (Forster et al., "On-Manifold
// Preintegration for Real-Time Visual-Inertial Odometry", IEEE T-RO 33(1), 2017, Sec. VI),
// rotation and velocity parts only, plus the knot-frame mean of the magnetometer.
//
// Sequence convention (core/conventions.h): gyro sample k acts over (t_{k-1}, t_k], so the
// interval from the knot at sample s0 to the knot at s1 integrates gyro samples s0+1 .. s1:
//   ΔR = Π_{k=s0+1}^{s1} Exp((ω_k − b̄) Δt_k) = R_{s0}^T R_{s1}.
#ifndef MIMU_SMOOTHER_PREINTEGRATION_H_
#define MIMU_SMOOTHER_PREINTEGRATION_H_

#include "core/params.h"
#include "core/types.h"

namespace mimu::smoother {

/// Noise of the preintegrated gyro and accelerometer factors (continuous-time densities).
struct PreintegrationNoise {
  /// Gyro white-noise density, rad/s/√Hz (default 0.005: loose, to absorb unmodelled gyro
  /// errors; MTw-class datasheet noise is ~0.0002).
  double gyr_noise_density = 0.005;
  /// Relative gyro rate error (unmodelled scale factor and misalignment), unitless (default
  /// 0.005): the per-sample rotation std grows by this fraction of |ω|·dt.
  double gyr_rate_error = 0.005;
  /// Accelerometer noise density of the velocity increments, m/s²/√Hz (default 0.05, loose for
  /// unmodelled accelerometer errors).
  double acc_noise_density = 0.05;
  /// Accelerometer sample k is a point sample at t_k (true, the simulator's model) or the mean
  /// specific force over (t_{k-1}, t_k] (false, default: what an IMU's decimation filter
  /// delivers), see Preintegrate().
  bool acc_at_sample_time = false;

  template <class V>
  void Visit(V& v) {
    v("gyr_noise_density", &gyr_noise_density, io::Positive());
    v("gyr_rate_error", &gyr_rate_error, io::AtLeast(0.0));
    v("acc_noise_density", &acc_noise_density, io::Positive());
    v("acc_at_sample_time", &acc_at_sample_time);
  }
};

struct KnotInterval {
  int s0 = 0;                    ///< sample index of the first knot
  int s1 = 0;                    ///< sample index of the next knot
  double dt = 0.0;               ///< t[s1] − t[s0], s
  Vec3 bias_lin = Vec3::Zero();  ///< gyro bias the integration was linearised at, rad/s
  Quat dR = Quat::Identity();    ///< ΔR(b̄) = R_{s0}^T R_{s1}
  /// First-order bias correction: ΔR(b) ≈ ΔR(b̄) · Exp(J_bias (b − b̄)) (Forster Eq. 44).
  Mat3 J_bias = Mat3::Zero();
  /// First-order correction for a gyro scale/misalignment error S (corrected rate
  /// ω + S ω, S row-major in 9 entries): ΔR(b, S) ≈ ΔR(b̄) · Exp(J_bias (b − b̄) + J_scale s).
  Eigen::Matrix<double, 3, 9> J_scale = Eigen::Matrix<double, 3, 9>::Zero();
  /// Isotropic std of the rotation error Log(ΔR_true^T ΔR), rad: white noise plus the
  /// rate-proportional error, summed over the samples.
  double rot_sigma = 0.0;
  /// Velocity increment in the first knot's frame: Σ ΔR_{s0,k-½} a_k Δt_k, m/s (ΔR_{s0,k}
  /// with PreintegrationNoise::acc_at_sample_time).
  Vec3 dv = Vec3::Zero();
  /// ∂dv/∂b_a for an accelerometer bias (a_true = a − b_a): −Σ ΔR_{s0,k-½} Δt_k (likewise).
  Mat3 J_dv_acc_bias = Mat3::Zero();
  double dv_sigma = 0.0;  ///< isotropic std of dv, m/s
  /// Knot-frame magnetometer means over samples s0+1 .. s1: mean ΔR_{s0,k} m_k and
  /// mean ΔR_{s0,k} (the latter maps a sensor-frame hard iron into the mean).
  Vec3 mag_mean = Vec3::Zero();
  Mat3 mag_rot_mean = Mat3::Zero();
  /// mean ΔR_{s0,k} A m_k for any 3x3 A is mag_outer_mean · vec(A), vec row-major: column
  /// 3j + l is mean ΔR_{s0,k}[:, j] m_k[l] (for a jointly estimated soft iron).
  Eigen::Matrix<double, 3, 9> mag_outer_mean = Eigen::Matrix<double, 3, 9>::Zero();
};

/// Integrates samples s0+1 .. s1 of `log` (gyro with bias `bias_lin` removed).
KnotInterval Preintegrate(const ImuLog& log, int s0, int s1, const Vec3& bias_lin,
                          const PreintegrationNoise& noise);

}  // namespace mimu::smoother

#endif  // MIMU_SMOOTHER_PREINTEGRATION_H_
