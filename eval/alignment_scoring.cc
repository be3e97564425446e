#include "eval/alignment_scoring.h"

#include <cmath>
#include <cstdio>

#include "core/signal.h"
#include "eval/metrics.h"

namespace mimu::eval {

AlignmentErrors CompareAlignment(const calib::AlignmentResult& est, const sim::SimOutput& sim) {
  AlignmentErrors e;
  const Alignment& tru = sim.true_alignment;
  e.time_offset_ms = 1e3 * (est.alignment.time_offset_s - tru.time_offset_s);
  e.clock_drift_ppm = est.alignment.clock_drift_ppm - tru.clock_drift_ppm;
  const QuatErrorAngles w = ErrorAngles(est.alignment.q_earth_mocap, tru.q_earth_mocap);
  e.world_tilt_deg = w.inclination * kRadToDeg;
  e.world_heading_deg = w.heading * kRadToDeg;
  // The estimated mocap orientation read at the true mocap times of the IMU samples.
  const Trajectory& q_mm = est.mocap_orientation;
  Alignment at_true_time = tru;
  at_true_time.q_earth_mocap = Quat::Identity();
  at_true_time.q_imu_marker = est.alignment.q_imu_marker;
  const Trajectory est_mocap_imu = calib::ReferenceOnImuTimestamps(q_mm, at_true_time, sim.truth.t);
  const Quat q_mocap_earth = tru.q_earth_mocap.conjugate();
  std::vector<Quat> err;
  double ss = 0.0;
  int n_ref = 0;
  for (int k = 0; k < sim.truth.size(); ++k) {
    if (!est_mocap_imu.q_wxyz.row(k).hasNaN()) {
      const Quat true_mocap_imu = q_mocap_earth * sim.truth.q(k);
      err.push_back((est_mocap_imu.q(k).conjugate() * true_mocap_imu).normalized());
    }
    if (!est.reference.q_wxyz.row(k).hasNaN()) {
      const double a = AngleBetween(est.reference.q(k), sim.truth.q(k));
      ss += a * a;
      ++n_ref;
    }
  }
  if (n_ref > 0) e.reference_rms_deg = std::sqrt(ss / n_ref) * kRadToDeg;
  if (!err.empty()) {
    const Quat mean = ChordalMean(err);
    e.body_deg = AngleBetween(mean, Quat::Identity()) * kRadToDeg;
    double s2 = 0.0;
    for (const Quat& q : err) {
      const double a = AngleBetween(q, mean);
      s2 += a * a;
    }
    e.body_scatter_deg = std::sqrt(s2 / static_cast<double>(err.size())) * kRadToDeg;
  }
  return e;
}

std::string FormatAlignmentErrors(const AlignmentErrors& e) {
  char buf[256];
  std::snprintf(buf, sizeof(buf),
                "body %.3f° (scatter %.3f°), time %+.3f ms, drift %+.2f ppm, world tilt %.3f°, "
                "heading %.3f°, reference %.3f° RMS",
                e.body_deg, e.body_scatter_deg, e.time_offset_ms, e.clock_drift_ppm,
                e.world_tilt_deg, e.world_heading_deg, e.reference_rms_deg);
  return buf;
}

}  // namespace mimu::eval
