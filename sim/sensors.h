// Sensor error models of a MEMS MIMU (Xsens MTw class) and the raw readings they produce.
//
//   gyr_raw = K_g ω_S + b_g + β(t) + n_g         β: bias random walk, β(0) = 0
//   acc_raw = K_a f_S + b_a + n_a                f_S = R_ES^T (a_E − g_E), specific force
//   mag_raw = D R_mag_imu h_S + b_m + n_m        h_S: true local field in the IMU frame
//
// K = I + scale errors (diagonal) + misalignment (off-diagonal), D symmetric positive definite
// (soft iron; symmetric so that it is separable from the rotation R_mag_imu, as an ellipsoid
// fit assumes), b_m the hard-iron offset. White noise is drawn per sample with standard
// deviation density·√(rate), so its integral grows like a random walk with that density:
// Var[∫ n dt] = density² · T (IEEE Std 952 angle random walk).
//
// The CORRECTION (core/types.h Calibration) is gyr_scale = K_g⁻¹, gyr_bias = b_g, the same for
// the accelerometer, mag_soft_iron A = D⁻¹, mag_hard_iron = b_m, q_imu_mag = q_mag_imu⁻¹, so
// Calibration::Apply(raw) = ideal readings + transformed noise (+ K_g⁻¹ β for the gyro).
#ifndef MIMU_SIM_SENSORS_H_
#define MIMU_SIM_SENSORS_H_

#include <cstdint>
#include <optional>

#include "core/types.h"
#include "sim/magnetic.h"

namespace mimu::sim {

/// Gyroscope. Defaults: Xsens MTw Awinda user manual (MW0502P), gyroscope specifications
/// (noise density 0.01 °/s/√Hz, in-run bias stability 10 °/h, non-linearity 0.1 % FS).
struct GyroParams {
  /// White rate noise density, °/s/√Hz. Default 0.01 (MTw).
  double noise_density_dps_sqrt_hz = 0.01;
  /// Constant bias, per-axis standard deviation of the draw, °/s. Default 0.25: the residual
  /// bias behind the integration drift of Fan et al. 2018, Fig. 8a (3.7–6.9° after ~22 s).
  double bias_std_dps = 0.25;
  /// Bias random walk density, °/s/√s. Default 1e-4: a 1σ excursion over 20 min of
  /// ≈ 12 °/h, the MTw's in-run bias stability (10 °/h) order.
  double bias_random_walk_dps_sqrt_s = 1e-4;
  /// Scale-factor error, per-axis standard deviation (fraction). Default 0.001 (0.1 %).
  double scale_error_std = 0.001;
  /// Axis misalignment (off-diagonal of K), standard deviation, deg. Default 0.1°.
  double misalignment_std_deg = 0.1;
  /// Fixed values instead of draws (absent/null: drawn from the seed).
  std::optional<Vec3> bias_rad_s;
  std::optional<Mat3> sensitivity;  ///< K_g: raw = K_g ω + ...

  template <class V>
  void Visit(V& v) {
    v("noise_density_dps_sqrt_hz", &noise_density_dps_sqrt_hz);
    v("bias_std_dps", &bias_std_dps);
    v("bias_random_walk_dps_sqrt_s", &bias_random_walk_dps_sqrt_s);
    v("scale_error_std", &scale_error_std);
    v("misalignment_std_deg", &misalignment_std_deg);
    v("bias_rad_s", &bias_rad_s);
    v("sensitivity", &sensitivity);
  }
};

/// Accelerometer. Defaults: MTw Awinda accelerometer noise density 200 µg/√Hz; offset and
/// scale are residuals after the factory calibration (a few mg, a few 0.1 %).
struct AccelParams {
  /// White noise density, µg/√Hz (1 µg = 9.80665e-6 m/s²). Default 200 (MTw).
  double noise_density_ug_sqrt_hz = 200.0;
  /// Constant bias, per-axis standard deviation, m/s². Default 0.05 (≈ 5 mg).
  double bias_std_m_s2 = 0.05;
  /// Scale-factor error standard deviation (fraction). Default 0.002.
  double scale_error_std = 0.002;
  /// Misalignment standard deviation, deg. Default 0.1°.
  double misalignment_std_deg = 0.1;
  std::optional<Vec3> bias_m_s2;
  std::optional<Mat3> sensitivity;  ///< K_a

  template <class V>
  void Visit(V& v) {
    v("noise_density_ug_sqrt_hz", &noise_density_ug_sqrt_hz);
    v("bias_std_m_s2", &bias_std_m_s2);
    v("scale_error_std", &scale_error_std);
    v("misalignment_std_deg", &misalignment_std_deg);
    v("bias_m_s2", &bias_m_s2);
    v("sensitivity", &sensitivity);
  }
};

/// Magnetometer (uncalibrated: what the calibration tool sees). Noise: MTw Awinda 0.2 mG/√Hz.
struct MagParams {
  /// White noise density, µT/√Hz (0.2 mGauss/√Hz = 0.02 µT/√Hz, MTw). At 100 Hz: 0.2 µT.
  double noise_density_ut_sqrt_hz = 0.02;
  /// Hard-iron offset, per-axis standard deviation, µT. Default 5 (≈ 10 % of the field: the
  /// order of offsets from a battery and electronics inside a small housing).
  double hard_iron_std_ut = 5.0;
  /// Soft iron D = I + diag(N(0, scale_std)) + symmetric off-diagonal N(0, offdiag_std),
  /// then scaled so that the correction D⁻¹ has trace 3 (the toolkit's normalisation).
  double soft_iron_scale_std = 0.05;
  double soft_iron_offdiag_std = 0.02;
  /// Rotation of the magnetometer axes relative to the IMU axes, per-axis rotation-vector
  /// standard deviation, deg. Default 1.5°.
  double rotation_std_deg = 1.5;
  std::optional<Vec3> hard_iron_ut;     ///< b_m (same meaning as truth.json hard_iron)
  std::optional<Mat3> distortion;       ///< D (truth.json soft_iron is D⁻¹)
  std::optional<Quat> rotation_to_imu;  ///< q_imu_mag, [w,x,y,z] (truth.json rotation_to_imu)

  template <class V>
  void Visit(V& v) {
    v("noise_density_ut_sqrt_hz", &noise_density_ut_sqrt_hz);
    v("hard_iron_std_ut", &hard_iron_std_ut);
    v("soft_iron_scale_std", &soft_iron_scale_std);
    v("soft_iron_offdiag_std", &soft_iron_offdiag_std);
    v("rotation_std_deg", &rotation_std_deg);
    v("hard_iron_ut", &hard_iron_ut);
    v("distortion", &distortion);
    v("rotation_to_imu_wxyz", &rotation_to_imu);
  }
};

struct SensorParams {
  GyroParams gyroscope;
  AccelParams accelerometer;
  MagParams magnetometer;

  /// Every error term zero (no noise, bias, scale, misalignment, iron, rotation): raw readings
  /// are the ideal ones. Tests switch terms back on one at a time.
  static SensorParams Ideal();
};

/// One simulated sensor: the drawn (or fixed) error terms.
struct SensorErrors {
  Vec3 gyr_bias = Vec3::Zero();  ///< b_g, rad/s
  Mat3 gyr_k = Mat3::Identity();
  Vec3 acc_bias = Vec3::Zero();  ///< b_a, m/s²
  Mat3 acc_k = Mat3::Identity();
  Vec3 mag_hard_iron = Vec3::Zero();  ///< b_m, µT
  Mat3 mag_distortion = Mat3::Identity();
  Quat q_mag_imu = Quat::Identity();

  /// The correction that undoes these errors (see the header comment), with the reference
  /// field of `earth`.
  Calibration Correction(const EarthFieldParams& earth) const;
};

/// Draws a sensor from the seed alone (Stream::kSensorErrors), always in the same order, then
/// applies the fixed overrides. Independent of scenario, rate and noise settings.
SensorErrors DrawSensorErrors(const SensorParams& params, uint64_t seed);

/// Raw readings at timestamps t from the true rate ω_S (rad/s), specific force f_S (m/s²) and
/// local field h_S (µT), all N x 3 in the IMU frame. Noise streams depend on (seed, tag).
/// gyr_bias_out (optional) receives b_g + β(t_k), the additive bias in the raw gyro reading.
ImuLog SimulateImu(const SensorParams& params, const SensorErrors& errors, const VecX& t,
                   const MatX3& omega, const MatX3& specific_force, const MatX3& field_sensor,
                   uint64_t seed, uint64_t tag, MatX3* gyr_bias_out);

}  // namespace mimu::sim

#endif  // MIMU_SIM_SENSORS_H_
