// Helpers shared by the simulator tests.
#ifndef MIMU_TESTS_SIM_SIM_TEST_HELPERS_H_
#define MIMU_TESTS_SIM_SIM_TEST_HELPERS_H_

#include <cmath>
#include <string>
#include <vector>

#include "core/conventions.h"
#include "core/types.h"
#include "sim/scenario_json.h"
#include "sim/scenarios.h"

namespace mimu::sim::testing {

/// Default parameters of `name` with an ideal (error-free) sensor and no mocap markers.
inline SimParams IdealParams(const std::string& name) {
  SimParams p = DefaultSimParams(name);
  p.sensor = SensorParams::Ideal();
  p.mocap.num_markers = 0;
  return p;
}

/// Integrates a gyro log from q0 in the toolkit's convention (q_k = q_{k-1} ⊗ Exp(ω_k Δt)).
inline std::vector<Quat> IntegrateGyro(const ImuLog& log, const Quat& q0) {
  std::vector<Quat> q(log.size());
  q[0] = q0;
  for (int k = 1; k < log.size(); ++k) {
    q[k] = IntegrateGyroStep(q[k - 1], log.gyr.row(k).transpose(), log.t[k] - log.t[k - 1]);
  }
  return q;
}

/// Magnitude ratio |m|/F and dip (deg) of calibrated readings, using the true orientation to
/// express the field in ENU (Fan et al. 2018, Eq. 17).
struct FieldStats {
  std::vector<double> ratio, dip_deg, heading_deg;
};
inline FieldStats ComputeFieldStats(const MatX3& mag_cal, const Trajectory& truth, double F) {
  FieldStats s;
  for (int k = 0; k < truth.size(); ++k) {
    const Vec3 m = mag_cal.row(k).transpose();
    const Vec3 h = truth.q(k) * m;
    s.ratio.push_back(m.norm() / F);
    s.dip_deg.push_back(std::asin(-h.z() / h.norm()) * kRadToDeg);
    s.heading_deg.push_back(std::atan2(h.x(), h.y()) * kRadToDeg);
  }
  return s;
}

}  // namespace mimu::sim::testing

#endif  // MIMU_TESTS_SIM_SIM_TEST_HELPERS_H_
