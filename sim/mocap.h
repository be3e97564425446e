// Optical motion capture model: a marker cluster rigidly attached to the IMU, seen by a mocap
// system with its own world frame, clock and sample rate (Fan et al. 2018, Section 3: a Vicon
// system with a three-marker rigid body served as the reference; aligned with rotations about
// three axes).
//
//   q_mocap_marker(t_m) = q_earth_mocap⁻¹ ⊗ q_ES(t_imu) ⊗ q_imu_marker ⊗ Exp(n),  n ~ N(0, σ²I)
//   t_mocap = (1 + clock_drift_ppm·1e-6) · t_imu + time_offset_s      (core/types.h Alignment)
//   marker_i(t_m) = R_mocap_earth (p_E + R_ES (lever_arm + R_imu_marker m_i) − origin) + noise
#ifndef MIMU_SIM_MOCAP_H_
#define MIMU_SIM_MOCAP_H_

#include <cstdint>
#include <optional>
#include <vector>

#include "core/params.h"
#include "core/types.h"
#include "sim/motion.h"

namespace mimu::sim {

/// Most markers a rigid body carries (the set-up always draws this many positions, so the
/// number used does not change the other draws).
constexpr int kMaxMarkers = 5;

struct MocapParams {
  /// Mocap sample rate, Hz. Default 120 (a common Vicon/OptiTrack setting).
  double rate_hz = 120.0;
  /// Orientation noise, per-axis rotation standard deviation, deg. Default 0.1° (rigid body of
  /// ~10 cm with sub-millimetre marker noise).
  double orientation_noise_deg = 0.1;
  /// Markers written to mocap.csv (0 = orientation only, at most kMaxMarkers). The scenario
  /// sets the default (4 for A and alignment, else 0).
  int num_markers = 0;
  /// Marker position noise, per-axis standard deviation, m. Default 0.3 mm.
  double marker_noise_m = 3e-4;
  /// Radius of the marker cluster around its origin, m. Default 6 cm.
  double cluster_radius_m = 0.06;
  /// Marker dropouts: gaps start at this rate per marker (1/s) and last U(min, max) s. A frame's
  /// orientation is NaN when fewer than 3 markers are seen. Defaults 0.05/s, 0.05–0.5 s.
  double marker_gap_rate_per_s = 0.05;
  double gap_min_s = 0.05;
  double gap_max_s = 0.5;
  /// Orientation gaps when no markers are simulated, 1/s. Default 0 (none).
  double orientation_gap_rate_per_s = 0.0;
  /// Alignment draws: time offset U(±max) s, clock drift U(±max) ppm, heading of the mocap world
  /// U(±180°), its tilt N(0, tilt_std_deg) per horizontal axis, q_imu_marker uniform on SO(3).
  double time_offset_max_s = 0.25;
  double clock_drift_max_ppm = 50.0;
  double tilt_std_deg = 0.5;
  /// Lever arm IMU origin -> marker-cluster origin (IMU frame), per-axis std, m. Default 3 cm.
  double lever_arm_std_m = 0.03;
  /// Mocap world origin in ENU, horizontal per-axis std, m. Default 1 m.
  double origin_std_m = 1.0;
  /// Fixed values instead of draws.
  std::optional<Quat> q_imu_marker;
  std::optional<Quat> q_earth_mocap;
  std::optional<double> time_offset_s;
  std::optional<double> clock_drift_ppm;

  template <class V>
  void Visit(V& v) {
    v("rate_hz", &rate_hz, io::Positive());
    v("orientation_noise_deg", &orientation_noise_deg);
    v("num_markers", &num_markers, io::Closed(0, kMaxMarkers));
    v("marker_noise_m", &marker_noise_m);
    v("cluster_radius_m", &cluster_radius_m);
    v("marker_gap_rate_per_s", &marker_gap_rate_per_s);
    v("gap_min_s", &gap_min_s, io::AtLeast(0.0));
    v("gap_max_s", &gap_max_s);
    v("orientation_gap_rate_per_s", &orientation_gap_rate_per_s);
    v("time_offset_max_s", &time_offset_max_s);
    v("clock_drift_max_ppm", &clock_drift_max_ppm);
    v("tilt_std_deg", &tilt_std_deg);
    v("lever_arm_std_m", &lever_arm_std_m);
    v("origin_std_m", &origin_std_m);
    v("q_imu_marker_wxyz", &q_imu_marker);
    v("q_earth_mocap_wxyz", &q_earth_mocap);
    v("time_offset_s", &time_offset_s);
    v("clock_drift_ppm", &clock_drift_ppm);
  }
};

/// The physical rig: alignment, lever arm, mocap origin, marker positions (marker frame).
struct MocapSetup {
  Alignment alignment;
  Vec3 lever_arm_imu_m = Vec3::Zero();
  Vec3 origin_enu_m = Vec3::Zero();
  std::vector<Vec3> markers_marker_m;  ///< kMaxMarkers positions
};

/// Draws the rig from the seed alone (Stream::kMocapSetup), then applies fixed overrides.
MocapSetup DrawMocapSetup(const MocapParams& params, uint64_t seed);

/// Samples the mocap log on its own clock over the IMU span of `motion` (frames whose IMU time
/// falls outside [t_0, t_N-1] or whose mocap time is negative are not recorded).
MocapLog SimulateMocap(const MocapParams& params, const MocapSetup& setup, const TrueMotion& motion,
                       const MotionPlan& plan, uint64_t seed, uint64_t tag);

}  // namespace mimu::sim

#endif  // MIMU_SIM_MOCAP_H_
