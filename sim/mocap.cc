#include "sim/mocap.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "sim/random.h"

namespace mimu::sim {
namespace {

constexpr double kMarkerHeightStdM = 0.015;  // markers sit on short posts of varying height
constexpr double kOriginVerticalStdM = 0.1;  // mocap origin height relative to ENU origin
constexpr int kMinMarkersForPose = 3;        // a rigid-body pose needs three markers

// Gap intervals [start, end) of a Poisson dropout process over [t0, t1].
std::vector<std::pair<double, double>> DrawGaps(double rate, double min_s, double max_s, double t0,
                                                double t1, Rng* rng) {
  std::vector<std::pair<double, double>> gaps;
  if (rate <= 0.0) return gaps;
  double t = t0 + rng->Exponential(rate);
  while (t < t1) {
    const double len = rng->Uniform(min_s, max_s);
    gaps.emplace_back(t, t + len);
    t += len + rng->Exponential(rate);
  }
  return gaps;
}

// Walks a sorted gap list with a cursor as time increases.
class GapCursor {
 public:
  explicit GapCursor(const std::vector<std::pair<double, double>>* gaps) : gaps_(gaps) {}
  bool InGap(double t) {
    while (i_ < gaps_->size() && (*gaps_)[i_].second <= t) ++i_;
    return i_ < gaps_->size() && (*gaps_)[i_].first <= t;
  }

 private:
  const std::vector<std::pair<double, double>>* gaps_;
  size_t i_ = 0;
};

}  // namespace

MocapSetup DrawMocapSetup(const MocapParams& p, uint64_t seed) {
  Rng rng(seed, Stream::kMocapSetup);
  MocapSetup s;
  // Fixed draw order (see DrawSensorErrors).
  s.alignment.q_imu_marker = rng.UniformRotation();
  const double heading = rng.Uniform(-kPi, kPi);
  const double tilt_x = rng.Normal() * p.tilt_std_deg * kDegToRad;
  const double tilt_y = rng.Normal() * p.tilt_std_deg * kDegToRad;
  s.alignment.q_earth_mocap =
      (QuatFromYaw(heading) * QuatExp(Vec3(tilt_x, tilt_y, 0.0))).normalized();
  s.alignment.time_offset_s = rng.Uniform(-p.time_offset_max_s, p.time_offset_max_s);
  s.alignment.clock_drift_ppm = rng.Uniform(-p.clock_drift_max_ppm, p.clock_drift_max_ppm);
  s.lever_arm_imu_m = rng.NormalVec3(p.lever_arm_std_m);
  // Drawn z, y, x in sequence (the order gcc gave the former one-expression form).
  const double origin_z = rng.Normal() * kOriginVerticalStdM;
  const double origin_y = rng.Normal() * p.origin_std_m;
  const double origin_x = rng.Normal() * p.origin_std_m;
  s.origin_enu_m = Vec3(origin_x, origin_y, origin_z);
  for (int i = 0; i < kMaxMarkers; ++i) {
    // Spread around the cluster like a star: angles roughly evenly spaced, so any three
    // markers are far from collinear.
    const double angle = 2.0 * kPi * i / kMaxMarkers + rng.Uniform(-0.3, 0.3);
    const double radius = p.cluster_radius_m * rng.Uniform(0.5, 1.0);
    s.markers_marker_m.emplace_back(radius * std::cos(angle), radius * std::sin(angle),
                                    rng.Normal() * kMarkerHeightStdM);
  }
  if (p.q_imu_marker) s.alignment.q_imu_marker = *p.q_imu_marker;
  if (p.q_earth_mocap) s.alignment.q_earth_mocap = *p.q_earth_mocap;
  if (p.time_offset_s) s.alignment.time_offset_s = *p.time_offset_s;
  if (p.clock_drift_ppm) s.alignment.clock_drift_ppm = *p.clock_drift_ppm;
  return s;
}

MocapLog SimulateMocap(const MocapParams& p, const MocapSetup& setup, const TrueMotion& motion,
                       const MotionPlan& plan, uint64_t seed, uint64_t tag) {
  CHECK_GT(p.rate_hz, 0.0);
  CHECK_GE(p.num_markers, 0);
  CHECK_LE(p.num_markers, kMaxMarkers);
  CHECK_GE(motion.size(), 2);
  const Alignment& al = setup.alignment;
  const double t_first = motion.t[0], t_last = motion.t[motion.size() - 1];
  // Mocap frames j with t_m = j / rate >= 0 and t_imu(t_m) within the IMU span.
  const long j0 = std::max<long>(
      0, static_cast<long>(std::ceil(al.ImuToMocapTime(t_first) * p.rate_hz - 1e-9)));
  const long j1 = static_cast<long>(std::floor(al.ImuToMocapTime(t_last) * p.rate_hz + 1e-9));
  const int m = static_cast<int>(std::max<long>(0, j1 - j0 + 1));

  Rng rng(seed, Stream::kMocapNoise, tag);
  const double tm0 = j0 / p.rate_hz, tm1 = j1 / p.rate_hz;
  std::vector<std::vector<std::pair<double, double>>> marker_gaps(kMaxMarkers);
  for (int i = 0; i < kMaxMarkers; ++i) {
    marker_gaps[i] = DrawGaps(p.marker_gap_rate_per_s, p.gap_min_s, p.gap_max_s, tm0, tm1, &rng);
  }
  const auto orientation_gaps =
      DrawGaps(p.orientation_gap_rate_per_s, p.gap_min_s, p.gap_max_s, tm0, tm1, &rng);

  const int nm = p.num_markers;
  MocapLog log;
  log.t.resize(m);
  log.q_wxyz.resize(m, 4);
  log.markers.resize(m, 3 * nm);
  std::vector<GapCursor> marker_cursor;
  for (int i = 0; i < kMaxMarkers; ++i) marker_cursor.emplace_back(&marker_gaps[i]);
  GapCursor orientation_cursor(&orientation_gaps);
  const Quat q_mocap_earth = al.q_earth_mocap.conjugate();
  const Mat3 r_mocap_earth = QuatToMatrix(q_mocap_earth);
  const Mat3 r_imu_marker = QuatToMatrix(al.q_imu_marker);
  const double sigma_q = p.orientation_noise_deg * kDegToRad;
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

  for (int r = 0; r < m; ++r) {
    const double tm = (j0 + r) / p.rate_hz;
    const double ti = al.MocapToImuTime(tm);
    log.t[r] = tm;
    const Quat q_es = motion.OrientationAt(ti);
    const Quat q =
        (q_mocap_earth * q_es * al.q_imu_marker * QuatExp(rng.NormalVec3(sigma_q))).normalized();
    bool lost = orientation_cursor.InGap(tm);
    if (nm > 0) {
      Vec3 pos, acc;
      plan.PositionAt(ti, &pos, &acc);
      const Mat3 r_es = QuatToMatrix(q_es);
      int seen = 0;
      for (int i = 0; i < nm; ++i) {
        const Vec3 noise = rng.NormalVec3(p.marker_noise_m);
        const bool gap = marker_cursor[i].InGap(tm);
        const Vec3 enu =
            pos + r_es * (setup.lever_arm_imu_m + r_imu_marker * setup.markers_marker_m[i]);
        const Vec3 xyz = r_mocap_earth * (enu - setup.origin_enu_m) + noise;
        if (gap) {
          log.markers.block<1, 3>(r, 3 * i).setConstant(kNaN);
        } else {
          log.markers.block<1, 3>(r, 3 * i) = xyz.transpose();
          ++seen;
        }
      }
      lost = lost || seen < kMinMarkersForPose;
    }
    if (lost) {
      log.q_wxyz.row(r).setConstant(kNaN);
    } else {
      // Sign kept continuous along the log (it follows the continuous truth).
      log.q_wxyz.row(r) << q.w(), q.x(), q.y(), q.z();
    }
  }
  return log;
}

}  // namespace mimu::sim
