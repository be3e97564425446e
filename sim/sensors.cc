#include "sim/sensors.h"

#include <glog/logging.h>

#include <cmath>

#include "sim/random.h"

namespace mimu::sim {
namespace {

constexpr double kMicroG = 1e-6 * kGravity;  // m/s² per µg

// I + diag(N(0, scale_std)) + off-diagonal N(0, misalignment).
Mat3 DrawSensitivity(double scale_std, double misalignment_rad, Rng* rng) {
  Mat3 k = Mat3::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      const double z = rng->Normal();
      k(r, c) += (r == c ? scale_std : misalignment_rad) * z;
    }
  }
  return k;
}

}  // namespace

SensorParams SensorParams::Ideal() {
  SensorParams p;
  p.gyroscope.noise_density_dps_sqrt_hz = 0.0;
  p.gyroscope.bias_std_dps = 0.0;
  p.gyroscope.bias_random_walk_dps_sqrt_s = 0.0;
  p.gyroscope.scale_error_std = 0.0;
  p.gyroscope.misalignment_std_deg = 0.0;
  p.accelerometer.noise_density_ug_sqrt_hz = 0.0;
  p.accelerometer.bias_std_m_s2 = 0.0;
  p.accelerometer.scale_error_std = 0.0;
  p.accelerometer.misalignment_std_deg = 0.0;
  p.magnetometer.noise_density_ut_sqrt_hz = 0.0;
  p.magnetometer.hard_iron_std_ut = 0.0;
  p.magnetometer.soft_iron_scale_std = 0.0;
  p.magnetometer.soft_iron_offdiag_std = 0.0;
  p.magnetometer.rotation_std_deg = 0.0;
  return p;
}

Calibration SensorErrors::Correction(const EarthFieldParams& earth) const {
  Calibration c;
  c.gyr_bias = gyr_bias;
  c.gyr_scale = gyr_k.inverse();
  c.acc_bias = acc_bias;
  c.acc_scale = acc_k.inverse();
  c.mag_hard_iron = mag_hard_iron;
  c.mag_soft_iron = mag_distortion.inverse();
  c.q_imu_mag = q_mag_imu.conjugate();
  c.field_magnitude = earth.magnitude_ut;
  c.dip_deg = earth.dip_deg;
  return c;
}

SensorErrors DrawSensorErrors(const SensorParams& p, uint64_t seed) {
  Rng rng(seed, Stream::kSensorErrors);
  SensorErrors e;
  // Fixed draw order: every term is drawn even when overridden, so an override (or a zero
  // spread) never changes the other terms of the same seed.
  e.gyr_bias = rng.NormalVec3(p.gyroscope.bias_std_dps * kDegToRad);
  e.gyr_k = DrawSensitivity(p.gyroscope.scale_error_std,
                            p.gyroscope.misalignment_std_deg * kDegToRad, &rng);
  e.acc_bias = rng.NormalVec3(p.accelerometer.bias_std_m_s2);
  e.acc_k = DrawSensitivity(p.accelerometer.scale_error_std,
                            p.accelerometer.misalignment_std_deg * kDegToRad, &rng);
  e.mag_hard_iron = rng.NormalVec3(p.magnetometer.hard_iron_std_ut);
  Mat3 d = Mat3::Identity();
  for (int i = 0; i < 3; ++i) d(i, i) += p.magnetometer.soft_iron_scale_std * rng.Normal();
  for (int r = 0; r < 3; ++r) {
    for (int c = r + 1; c < 3; ++c) {
      d(r, c) = d(c, r) = p.magnetometer.soft_iron_offdiag_std * rng.Normal();
    }
  }
  // One soft-iron normalisation for the toolkit: the correction A = D⁻¹ has trace 3, as the
  // calibration fit and the smoother estimate it (calib/mag_ellipsoid.h; a log cannot fix the
  // magnetometer's gain), so truth.json compares with their output without a rescale.
  e.mag_distortion = d * (d.inverse().trace() / 3.0);
  e.q_mag_imu = QuatExp(rng.NormalVec3(p.magnetometer.rotation_std_deg * kDegToRad));

  if (p.gyroscope.bias_rad_s) e.gyr_bias = *p.gyroscope.bias_rad_s;
  if (p.gyroscope.sensitivity) e.gyr_k = *p.gyroscope.sensitivity;
  if (p.accelerometer.bias_m_s2) e.acc_bias = *p.accelerometer.bias_m_s2;
  if (p.accelerometer.sensitivity) e.acc_k = *p.accelerometer.sensitivity;
  if (p.magnetometer.hard_iron_ut) e.mag_hard_iron = *p.magnetometer.hard_iron_ut;
  if (p.magnetometer.distortion) e.mag_distortion = *p.magnetometer.distortion;
  if (p.magnetometer.rotation_to_imu) e.q_mag_imu = p.magnetometer.rotation_to_imu->conjugate();
  return e;
}

ImuLog SimulateImu(const SensorParams& p, const SensorErrors& e, const VecX& t, const MatX3& omega,
                   const MatX3& specific_force, const MatX3& field_sensor, uint64_t seed,
                   uint64_t tag, MatX3* gyr_bias_out) {
  const int n = static_cast<int>(t.size());
  CHECK_EQ(omega.rows(), n);
  CHECK_EQ(specific_force.rows(), n);
  CHECK_EQ(field_sensor.rows(), n);
  CHECK_GE(n, 2);
  const double dt = (t[n - 1] - t[0]) / (n - 1);
  const double rate = 1.0 / dt;
  // Per-sample white-noise standard deviations: density · √(rate) (see header).
  const double sigma_g = p.gyroscope.noise_density_dps_sqrt_hz * kDegToRad * std::sqrt(rate);
  const double sigma_a = p.accelerometer.noise_density_ug_sqrt_hz * kMicroG * std::sqrt(rate);
  const double sigma_m = p.magnetometer.noise_density_ut_sqrt_hz * std::sqrt(rate);
  const double sigma_rw = p.gyroscope.bias_random_walk_dps_sqrt_s * kDegToRad;

  Rng gyr_rng(seed, Stream::kGyroNoise, tag);
  Rng acc_rng(seed, Stream::kAccNoise, tag);
  Rng mag_rng(seed, Stream::kMagNoise, tag);
  const Mat3 mag_m = e.mag_distortion * QuatToMatrix(e.q_mag_imu);

  ImuLog log;
  log.t = t;
  log.gyr.resize(n, 3);
  log.acc.resize(n, 3);
  log.mag.resize(n, 3);
  if (gyr_bias_out) gyr_bias_out->resize(n, 3);
  Vec3 walk = Vec3::Zero();
  for (int k = 0; k < n; ++k) {
    if (k > 0) walk += gyr_rng.NormalVec3(sigma_rw * std::sqrt(t[k] - t[k - 1]));
    const Vec3 bias = e.gyr_bias + walk;
    const Vec3 w = omega.row(k).transpose();
    const Vec3 f = specific_force.row(k).transpose();
    const Vec3 h = field_sensor.row(k).transpose();
    log.gyr.row(k) = (e.gyr_k * w + bias + gyr_rng.NormalVec3(sigma_g)).transpose();
    log.acc.row(k) = (e.acc_k * f + e.acc_bias + acc_rng.NormalVec3(sigma_a)).transpose();
    log.mag.row(k) = (mag_m * h + e.mag_hard_iron + mag_rng.NormalVec3(sigma_m)).transpose();
    if (gyr_bias_out) gyr_bias_out->row(k) = bias.transpose();
  }
  return log;
}

}  // namespace mimu::sim
