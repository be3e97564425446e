#include "eval/metrics.h"

#include <cmath>
#include <limits>
#include <string>

#include "core/error.h"
#include "core/signal.h"

namespace mimu::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Sums of squared errors (rad²) over one set of samples.
struct SquaredSums {
  double total = 0.0, heading = 0.0, inclination = 0.0, roll = 0.0, pitch = 0.0, yaw = 0.0;
  int n = 0;
  void Add(const QuatErrorAngles& e, const Vec3& euler_err) {
    total += e.total * e.total;
    heading += e.heading * e.heading;
    inclination += e.inclination * e.inclination;
    roll += euler_err[0] * euler_err[0];
    pitch += euler_err[1] * euler_err[1];
    yaw += euler_err[2] * euler_err[2];
    ++n;
  }
  RmseSet Rmse() const {
    RmseSet r;
    r.samples = n;
    const auto f = [this](double s) { return n > 0 ? std::sqrt(s / n) * kRadToDeg : kNaN; };
    r.total_deg = f(total);
    r.heading_deg = f(heading);
    r.inclination_deg = f(inclination);
    r.roll_deg = f(roll);
    r.pitch_deg = f(pitch);
    r.yaw_deg = f(yaw);
    return r;
  }
};

/// Euler errors [roll, pitch, yaw] (rad), each wrapped to (−π, π].
Vec3 EulerError(const Quat& q_est, const Quat& q_ref) {
  const Vec3 e = QuatToEulerZyx(q_est);
  const Vec3 r = QuatToEulerZyx(q_ref);
  return Vec3(WrapAngle(e[0] - r[0]), WrapAngle(e[1] - r[1]), WrapAngle(e[2] - r[2]));
}

/// JSON has no NaN: an undefined figure (empty set) is null.
nlohmann::json NumberOrNull(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

void AddSetJson(nlohmann::json* j, const RmseSet& s, const std::string& suffix) {
  (*j)["total_rmse" + suffix + "_deg"] = NumberOrNull(s.total_deg);
  (*j)["heading_rmse" + suffix + "_deg"] = NumberOrNull(s.heading_deg);
  (*j)["inclination_rmse" + suffix + "_deg"] = NumberOrNull(s.inclination_deg);
  (*j)["roll_rmse" + suffix + "_deg"] = NumberOrNull(s.roll_deg);
  (*j)["pitch_rmse" + suffix + "_deg"] = NumberOrNull(s.pitch_deg);
  (*j)["yaw_rmse" + suffix + "_deg"] = NumberOrNull(s.yaw_deg);
  (*j)[suffix.empty() ? "samples" : "samples" + suffix] = s.samples;
}

/// Mean over finite values; NaN when none.
struct FiniteMean {
  double sum = 0.0;
  int n = 0;
  void Add(double v) {
    if (std::isfinite(v)) {
      sum += v;
      ++n;
    }
  }
  double Get() const { return n > 0 ? sum / n : kNaN; }
};

RmseSet MeanSet(const std::vector<OrientationMetrics>& trials, RmseSet OrientationMetrics::*set) {
  FiniteMean total, heading, inclination, roll, pitch, yaw;
  RmseSet out;
  for (const auto& m : trials) {
    const RmseSet& s = m.*set;
    total.Add(s.total_deg);
    heading.Add(s.heading_deg);
    inclination.Add(s.inclination_deg);
    roll.Add(s.roll_deg);
    pitch.Add(s.pitch_deg);
    yaw.Add(s.yaw_deg);
    out.samples += s.samples;
  }
  out.total_deg = total.Get();
  out.heading_deg = heading.Get();
  out.inclination_deg = inclination.Get();
  out.roll_deg = roll.Get();
  out.pitch_deg = pitch.Get();
  out.yaw_deg = yaw.Get();
  return out;
}

}  // namespace

QuatErrorAngles ErrorAngles(const Quat& q_est, const Quat& q_ref) {
  Quat e = (q_est.normalized() * q_ref.normalized().conjugate()).normalized();
  if (e.w() < 0.0) e.coeffs() = -e.coeffs();  // q and −q are the same rotation
  const double w = e.w(), x = e.x(), y = e.y(), z = e.z();
  QuatErrorAngles a;
  // 2·acos|w| = 2·atan2(|v|, |w|) for a unit quaternion; the atan2 form is exact near 0 where
  // acos loses half the digits (acos(1 − ε) ≈ sqrt(2ε)).
  a.total = 2.0 * std::atan2(std::sqrt(x * x + y * y + z * z), w);
  a.heading = 2.0 * std::atan2(std::abs(z), w);                                  // 2·atan|z/w|
  a.inclination = 2.0 * std::atan2(std::sqrt(x * x + y * y), std::hypot(w, z));  // 2·acos√(w²+z²)
  a.heading_signed = WrapAngle(2.0 * std::atan2(z, w));
  return a;
}

nlohmann::json OrientationMetrics::ToJson() const {
  nlohmann::json j = nlohmann::json::object();
  AddSetJson(&j, all, "");
  AddSetJson(&j, static_, "_static");
  AddSetJson(&j, dynamic, "_dynamic");
  j["samples_in_mask"] = samples_in_mask;
  j["reference_nan_skipped"] = reference_nan_skipped;
  j["estimate_nan_skipped"] = estimate_nan_skipped;
  j["omega_nan_skipped"] = omega_nan_skipped;
  j["heading_offset_removed"] = heading_offset_removed;
  j["heading_offset_deg"] = NumberOrNull(heading_offset_deg);
  j["time_offset_removed"] = time_offset_removed;
  j["time_offset_s"] = NumberOrNull(time_offset_s);
  j["constant_rotations_removed"] = constant_rotations_removed;
  if (constant_rotations_removed) {
    j["earth_rotation_deg"] = {earth_rotation_deg.x(), earth_rotation_deg.y(),
                               earth_rotation_deg.z()};
    j["sensor_rotation_deg"] = {sensor_rotation_deg.x(), sensor_rotation_deg.y(),
                                sensor_rotation_deg.z()};
  }
  return j;
}

OrientationMetrics ScoreOrientation(const Trajectory& estimate, const Trajectory& reference,
                                    const VecX& mask, const MatX3& angular_velocity,
                                    const ScoreOptions& options) {
  const int n = reference.size();
  if (estimate.size() != n) {
    throw Error("score: estimate has " + std::to_string(estimate.size()) +
                " samples but the reference has " + std::to_string(n) +
                " (resample the reference onto the estimate's timestamps first)");
  }
  if (mask.size() != 0 && mask.size() != n) {
    throw Error("score: mask has " + std::to_string(mask.size()) + " entries, expected " +
                std::to_string(n));
  }
  if (angular_velocity.rows() != 0 && angular_velocity.rows() != n) {
    throw Error("score: angular velocity has " + std::to_string(angular_velocity.rows()) +
                " rows, expected " + std::to_string(n));
  }
  const MatX3 omega =
      angular_velocity.rows() == n ? angular_velocity : AngularVelocityFromOrientation(reference);

  OrientationMetrics m;
  std::vector<int> used;
  used.reserve(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) {
    // A NaN mask entry (e.g. a resampled flag outside the reference range) selects nothing.
    if (mask.size() != 0 && !(mask[k] != 0.0 && std::isfinite(mask[k]))) continue;
    ++m.samples_in_mask;
    if (reference.q_wxyz.row(k).hasNaN()) {
      ++m.reference_nan_skipped;
      continue;
    }
    if (!estimate.q_wxyz.row(k).allFinite()) {
      ++m.estimate_nan_skipped;
      continue;
    }
    used.push_back(k);
  }

  Quat heading_fix = Quat::Identity();
  if (options.remove_heading_offset && !used.empty()) {
    // Circular mean of the signed heading error: the constant rotation about earth z that best
    // aligns the two headings without being pulled by wrap-around at ±180°.
    double s = 0.0, c = 0.0;
    for (int k : used) {
      const double d = ErrorAngles(estimate.q(k), reference.q(k)).heading_signed;
      s += std::sin(d);
      c += std::cos(d);
    }
    const double offset = std::atan2(s, c);
    heading_fix = QuatFromYaw(-offset);
    m.heading_offset_removed = true;
    m.heading_offset_deg = offset * kRadToDeg;
  } else if (options.remove_heading_offset) {
    m.heading_offset_removed = true;
  }

  SquaredSums all, stat, dyn;
  for (int k : used) {
    const Quat q_est = heading_fix * estimate.q(k);
    const Quat q_ref = reference.q(k);
    const QuatErrorAngles e = ErrorAngles(q_est, q_ref);
    const Vec3 euler = EulerError(q_est, q_ref);
    all.Add(e, euler);
    const double w = omega.row(k).norm();
    if (!std::isfinite(w)) {
      ++m.omega_nan_skipped;
    } else if (w < options.static_threshold_rad_s) {
      stat.Add(e, euler);
    } else {
      dyn.Add(e, euler);
    }
  }
  m.all = all.Rmse();
  m.static_ = stat.Rmse();
  m.dynamic = dyn.Rmse();
  return m;
}

OrientationMetrics ScoreOrientation(const Trajectory& estimate, const Trajectory& reference,
                                    const ScoreOptions& options) {
  return ScoreOrientation(estimate, reference, VecX(), MatX3(0, 3), options);
}

VecX MovementMask(const Trajectory& reference, const std::string& source) {
  const VecX* movement = reference.extra.Find("movement");
  if (movement == nullptr) {
    throw Error(source + ": missing required column 'movement' (needed for --mask movement)");
  }
  return *movement;
}

OrientationMetrics MeanOfTrials(const std::vector<OrientationMetrics>& trials) {
  OrientationMetrics out;
  out.all = MeanSet(trials, &OrientationMetrics::all);
  out.static_ = MeanSet(trials, &OrientationMetrics::static_);
  out.dynamic = MeanSet(trials, &OrientationMetrics::dynamic);
  FiniteMean offset;
  for (const auto& m : trials) {
    out.samples_in_mask += m.samples_in_mask;
    out.reference_nan_skipped += m.reference_nan_skipped;
    out.estimate_nan_skipped += m.estimate_nan_skipped;
    out.omega_nan_skipped += m.omega_nan_skipped;
    out.heading_offset_removed = out.heading_offset_removed || m.heading_offset_removed;
    offset.Add(m.heading_offset_deg);
  }
  out.heading_offset_deg = trials.empty() ? 0.0 : offset.Get();
  return out;
}

nlohmann::json EulerDeviation::ToJson() const {
  return {{"max_roll_deviation_deg", max_abs_deg[0]},
          {"max_pitch_deviation_deg", max_abs_deg[1]},
          {"max_yaw_deviation_deg", max_abs_deg[2]},
          {"initial_roll_deg", initial_deg[0]},
          {"initial_pitch_deg", initial_deg[1]},
          {"initial_yaw_deg", initial_deg[2]},
          {"t_initial", t_initial},
          {"samples", samples}};
}

EulerDeviation MaxEulerDeviation(const Trajectory& estimate, double t0, double t1) {
  EulerDeviation d;
  Vec3 initial = Vec3::Zero();
  bool have_initial = false;
  for (int k = 0; k < estimate.size(); ++k) {
    if (estimate.t[k] < t0 || estimate.t[k] > t1) continue;
    if (estimate.q_wxyz.row(k).hasNaN()) continue;
    const Vec3 e = QuatToEulerZyx(estimate.q(k));
    if (!have_initial) {
      initial = e;
      have_initial = true;
      d.t_initial = estimate.t[k];
      d.initial_deg = e * kRadToDeg;
    }
    for (int a = 0; a < 3; ++a) {
      d.max_abs_deg[a] =
          std::max(d.max_abs_deg[a], std::abs(WrapAngle(e[a] - initial[a])) * kRadToDeg);
    }
    ++d.samples;
  }
  if (!have_initial) {
    throw Error("max deviation: no valid sample in the window [" + std::to_string(t0) + ", " +
                std::to_string(t1) + "] s");
  }
  return d;
}

}  // namespace mimu::eval
