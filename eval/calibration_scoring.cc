#include "eval/calibration_scoring.h"

#include <cmath>
#include <cstdio>
#include <random>

#include "core/conventions.h"

namespace mimu::eval {

CalibrationErrors CompareCalibration(const Calibration& est, const sim::SimOutput& sim) {
  const Calibration& tru = sim.true_calibration;
  CalibrationErrors e;
  const double s = 3.0 / tru.mag_soft_iron.trace();
  const Mat3 a_true = s * tru.mag_soft_iron;
  const double f_true = tru.field_magnitude;
  e.hard_iron_rel = (est.mag_hard_iron - tru.mag_hard_iron).norm() / f_true;
  e.soft_iron_rel = (est.mag_soft_iron - a_true).norm() / a_true.norm();
  e.field_rel = std::abs(est.field_magnitude - s * f_true) / (s * f_true);
  e.rotation_deg = AngleBetween(est.q_imu_mag, tru.q_imu_mag) * kRadToDeg;
  e.dip_deg = std::abs(est.dip_deg - tru.dip_deg);
  e.gyro_bias_dps = (est.gyr_bias - tru.gyr_bias).norm() * kRadToDeg;
  const ImuLog cal = est.Apply(sim.imu);
  const ImuLog ideal = tru.Apply(sim.imu);
  const VecX& hx = *sim.truth.extra.Find("mag_true_x");
  const VecX& hy = *sim.truth.extra.Find("mag_true_y");
  const VecX& hz = *sim.truth.extra.Find("mag_true_z");
  const VecX& disturbed = *sim.truth.extra.Find("mag_disturbed");
  const auto angle = [](const Vec3& a, const Vec3& b) {
    return std::atan2(a.cross(b).norm(), a.dot(b));
  };
  double ss = 0.0, ss_field = 0.0, ss_floor = 0.0, sum = 0.0, sum2 = 0.0;
  int n = 0;
  for (int i = 0; i < cal.size(); ++i) {
    if (disturbed[i] > 0.5) continue;
    const Vec3 m = cal.mag.row(i).transpose();
    const Vec3 h(hx[i], hy[i], hz[i]);
    const Vec3 m_ideal = ideal.mag.row(i).transpose();
    ss += std::pow(angle(m, m_ideal), 2);
    ss_field += std::pow(angle(m, h), 2);
    ss_floor += std::pow(angle(m_ideal, h), 2);
    sum += m.norm();
    sum2 += m.squaredNorm();
    ++n;
  }
  e.direction_rms_deg = std::sqrt(ss / n) * kRadToDeg;
  e.direction_vs_field_deg = std::sqrt(ss_field / n) * kRadToDeg;
  e.direction_floor_deg = std::sqrt(ss_floor / n) * kRadToDeg;
  const double mean = sum / n;
  e.norm_spread = std::sqrt(std::max(0.0, sum2 / n - mean * mean)) / mean;
  return e;
}

void DisturbTenPercent(uint64_t seed, sim::SimOutput* sim) {
  std::mt19937 rng(static_cast<uint32_t>(seed));
  std::normal_distribution<double> g(0.0, 1.0);
  const int n = sim->imu.size();
  const int block = n / 100;
  VecX& flag = *const_cast<VecX*>(sim->truth.extra.Find("mag_disturbed"));
  for (int k = 0; k < 10; ++k) {
    // Drawn z, y, x in sequence: one order on every compiler (the one gcc gave the former
    // one-expression form, whose argument order was unspecified).
    const double dz = g(rng), dy = g(rng), dx = g(rng);
    const Vec3 d = 0.3 * sim->true_calibration.field_magnitude * Vec3(dx, dy, dz).normalized();
    const int first = (2 * k + 1) * n / 20 - block / 2;
    for (int i = first; i < first + block; ++i) {
      sim->imu.mag.row(i) += d.transpose();
      flag[i] = 1.0;
    }
  }
}

std::string FormatCalibrationErrors(const CalibrationErrors& e) {
  char buf[512];
  std::snprintf(buf, sizeof(buf),
                "hard iron %.4f %% of F, soft iron %.4f %%, F %.4f %%, rotation %.4f deg, dip "
                "%.4f deg, gyro bias %.5f deg/s, direction rms %.4f deg (vs true field %.4f, true "
                "calibration %.4f), norm spread %.4f %%",
                100 * e.hard_iron_rel, 100 * e.soft_iron_rel, 100 * e.field_rel, e.rotation_deg,
                e.dip_deg, e.gyro_bias_dps, e.direction_rms_deg, e.direction_vs_field_deg,
                e.direction_floor_deg, 100 * e.norm_spread);
  return buf;
}

}  // namespace mimu::eval
