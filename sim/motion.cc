#include "sim/motion.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>

namespace mimu::sim {
namespace {

// Minimum-jerk (quintic smoothstep) profile S(x) = 10x³ − 15x⁴ + 6x⁵ on [0, 1] and its
// derivatives (Flash & Hogan 1985): zero velocity and acceleration at both ends.
double MinJerk(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * x * (10.0 + x * (-15.0 + 6.0 * x));
}
double MinJerkD1(double x) {
  if (x <= 0.0 || x >= 1.0) return 0.0;
  return 30.0 * x * x * (1.0 - x) * (1.0 - x);
}
double MinJerkD2(double x) {
  if (x <= 0.0 || x >= 1.0) return 0.0;
  return x * (60.0 + x * (-180.0 + 120.0 * x));
}
// Peak of S'(x): the minimum-jerk peak rate is 15/8 of the mean rate.
constexpr double kMinJerkPeakOverMean = 15.0 / 8.0;

// A window that rises over `ramp` s with the minimum-jerk profile, stays at 1 and falls over the
// last `ramp` s of [0, T]; w, w' and w'' at τ.
struct Window {
  double w, d1, d2;
};
Window SmoothWindow(double tau, double T, double ramp) {
  if (tau <= 0.0 || tau >= T) return {0.0, 0.0, 0.0};
  if (tau < ramp) {
    const double x = tau / ramp;
    return {MinJerk(x), MinJerkD1(x) / ramp, MinJerkD2(x) / (ramp * ramp)};
  }
  if (tau > T - ramp) {
    const double x = (T - tau) / ramp;
    return {MinJerk(x), -MinJerkD1(x) / ramp, MinJerkD2(x) / (ramp * ramp)};
  }
  return {1.0, 0.0, 0.0};
}

}  // namespace

Quat TrueMotion::OrientationAt(double tq) const {
  const int n = size();
  CHECK_GE(n, 2);
  if (tq <= t[0]) return q(0);
  if (tq >= t[n - 1]) return q(n - 1);
  const double dt = t[1] - t[0];
  int k = static_cast<int>(std::ceil((tq - t[0]) / dt));
  k = std::clamp(k, 1, n - 1);
  while (k > 1 && t[k - 1] >= tq) --k;
  while (k < n - 1 && t[k] < tq) ++k;
  const Vec3 w = omega.row(k).transpose();
  return IntegrateGyroStep(q(k - 1), w, tq - t[k - 1]);
}

MotionPlan::MotionPlan(const MotionParams& params, const Vec3& start_pos_enu, uint64_t seed,
                       uint64_t tag)
    : params_(params), rng_(seed, Stream::kMotion, tag), base_pos_(start_pos_enu) {
  CHECK_GE(params_.rotation_harmonics, 1);
  CHECK_LE(params_.rotation_harmonics, kMaxHarmonics);
}

void MotionPlan::Append(const Segment& s_in) {
  Segment s = s_in;
  s.t0 = end_time_;
  s.t1 = end_time_ + (s_in.t1 - s_in.t0);
  if (s.kind != Kind::kMove) s.pos_to = s.pos_from = base_pos_;
  segments_.push_back(s);
  end_time_ = s.t1;
  base_pos_ = s.pos_to;
}

void MotionPlan::Static(double duration_s) {
  CHECK_GE(duration_s, 0.0);
  if (duration_s == 0.0) return;
  Segment s;
  s.kind = Kind::kStatic;
  s.t1 = duration_s;
  Append(s);
}

void MotionPlan::ManualRotation(double duration_s, double rms_speed_rad_s, Sway sway) {
  CHECK_GT(duration_s, 0.0);
  Segment s;
  s.kind = Kind::kManual;
  s.t1 = duration_s;
  s.ramp = std::min(params_.ramp_s, 0.5 * duration_s);
  s.harmonics = params_.rotation_harmonics;
  double power = 0.0;  // time average of |ω|² without the window: Σ_j |c_j|² / 2
  for (int j = 0; j < s.harmonics; ++j) {
    s.coeff[j] = rng_.NormalVec3(1.0);
    s.freq[j] = rng_.Uniform(params_.rotation_min_frequency_hz, params_.rotation_max_frequency_hz);
    s.phase[j] = rng_.Uniform(0.0, 2.0 * kPi);
    power += 0.5 * s.coeff[j].squaredNorm();
  }
  const double scale = power > 0.0 ? rms_speed_rad_s / std::sqrt(power) : 0.0;
  for (int j = 0; j < s.harmonics; ++j) s.coeff[j] *= scale;
  s.sway = sway == Sway::kOn && params_.sway_amplitude_m > 0.0;
  for (int i = 0; i < 3; ++i) {
    // Draw even when sway is off so toggling it does not shift later draws.
    s.sway_amp[i] = params_.sway_amplitude_m * rng_.Uniform(0.5, 1.0);
    s.sway_freq[i] = rng_.Uniform(params_.sway_min_frequency_hz, params_.sway_max_frequency_hz);
    s.sway_phase[i] = rng_.Uniform(0.0, 2.0 * kPi);
  }
  Append(s);
}

double MotionPlan::RotateDuration(double angle_rad, double peak_rate_rad_s, double min_s) {
  CHECK_GT(peak_rate_rad_s, 0.0);
  return std::max(min_s, kMinJerkPeakOverMean * std::abs(angle_rad) / peak_rate_rad_s);
}

void MotionPlan::RotateBy(const Vec3& rotvec_body, double duration_s) {
  CHECK_GT(duration_s, 0.0);
  Segment s;
  s.kind = Kind::kRotateBy;
  s.t1 = duration_s;
  s.angle = rotvec_body.norm();
  s.axis = s.angle > 0.0 ? Vec3(rotvec_body / s.angle) : Vec3::UnitX();
  Append(s);
}

void MotionPlan::Oscillate(const Vec3& axis_body, double amplitude_rad, double frequency_hz,
                           int cycles) {
  CHECK_GT(frequency_hz, 0.0);
  CHECK_GE(cycles, 1);
  Segment s;
  s.kind = Kind::kOscillate;
  s.t1 = cycles / frequency_hz;
  s.axis = axis_body.normalized();
  s.angle = amplitude_rad;
  s.frequency = frequency_hz;
  s.ramp = 0.5 / frequency_hz;  // half a period: the amplitude builds up over the first swing
  Append(s);
}

void MotionPlan::MoveTo(const Vec3& target_enu_m, double duration_s) {
  CHECK_GT(duration_s, 0.0);
  Segment s;
  s.kind = Kind::kMove;
  s.t1 = duration_s;
  s.pos_from = base_pos_;
  s.pos_to = target_enu_m;
  Append(s);
}

Vec3 MotionPlan::RotationIncrement(const Segment& s, double a, double b) {
  a = std::max(a, s.t0);
  b = std::min(b, s.t1);
  if (!(b > a)) return Vec3::Zero();
  const double T = s.t1 - s.t0;
  switch (s.kind) {
    case Kind::kStatic:
    case Kind::kMove:
      return Vec3::Zero();
    case Kind::kRotateBy:
      // Single axis: the exact angle difference, so the segment ends exactly on its target.
      return s.axis * (s.angle * (MinJerk((b - s.t0) / T) - MinJerk((a - s.t0) / T)));
    case Kind::kOscillate: {
      auto theta = [&](double t) {
        const double tau = t - s.t0;
        return s.angle * SmoothWindow(tau, T, s.ramp).w * std::sin(2.0 * kPi * s.frequency * tau);
      };
      return s.axis * (theta(b) - theta(a));
    }
    case Kind::kManual: {
      // Multi-axis rate: the midpoint value stands for the interval (it defines the truth,
      // which is then integrated exactly).
      const double tau = 0.5 * (a + b) - s.t0;
      Vec3 w = Vec3::Zero();
      for (int j = 0; j < s.harmonics; ++j) {
        w += s.coeff[j] * std::sin(2.0 * kPi * s.freq[j] * tau + s.phase[j]);
      }
      return w * (SmoothWindow(tau, T, s.ramp).w * (b - a));
    }
  }
  return Vec3::Zero();
}

void MotionPlan::SegmentPosition(const Segment& s, double t, Vec3* pos, Vec3* acc) {
  const double T = s.t1 - s.t0;
  const double tau = t - s.t0;
  if (s.kind == Kind::kMove) {
    const Vec3 d = s.pos_to - s.pos_from;
    *pos = s.pos_from + d * MinJerk(tau / T);
    *acc = d * (MinJerkD2(tau / T) / (T * T));
  } else {
    *pos = s.pos_from;
    acc->setZero();
  }
  if (s.sway) {
    // p = W(τ) A sin(Ωτ + φ); p'' = W'' s + 2 W' s' + W s''.
    const Window w = SmoothWindow(tau, T, s.ramp);
    for (int i = 0; i < 3; ++i) {
      const double om = 2.0 * kPi * s.sway_freq[i];
      const double sn = std::sin(om * tau + s.sway_phase[i]);
      const double cs = std::cos(om * tau + s.sway_phase[i]);
      const double A = s.sway_amp[i];
      (*pos)[i] += w.w * A * sn;
      (*acc)[i] += w.d2 * A * sn + 2.0 * w.d1 * A * om * cs - w.w * A * om * om * sn;
    }
  }
}

int MotionPlan::SegmentIndex(double t) const {
  // Last segment with t0 <= t.
  auto it = std::upper_bound(segments_.begin(), segments_.end(), t,
                             [](double v, const Segment& s) { return v < s.t0; });
  return static_cast<int>(it - segments_.begin()) - 1;
}

void MotionPlan::PositionAt(double t, Vec3* pos, Vec3* acc) const {
  const int i = SegmentIndex(t);
  if (segments_.empty() || t >= end_time_) {
    *pos = base_pos_;
    acc->setZero();
    return;
  }
  SegmentPosition(segments_[std::max(i, 0)], std::max(t, 0.0), pos, acc);
}

TrueMotion MotionPlan::Sample(double rate_hz, double duration_s, const Quat& q0) const {
  CHECK_GT(rate_hz, 0.0);
  CHECK_GT(duration_s, 0.0);
  const int n = static_cast<int>(std::llround(duration_s * rate_hz)) + 1;
  TrueMotion m;
  m.t.resize(n);
  m.q_wxyz.resize(n, 4);
  m.omega.resize(n, 3);
  m.pos_enu.resize(n, 3);
  m.acc_enu.resize(n, 3);
  m.specific_force.resize(n, 3);
  m.rest.resize(n);
  Quat q = q0.normalized();
  const Vec3 g_enu = GravityEnu();
  size_t cursor = 0;
  for (int k = 0; k < n; ++k) {
    const double tk = k / rate_hz;
    m.t[k] = tk;
    Vec3 w = Vec3::Zero();
    if (k > 0) {
      const double a = m.t[k - 1];
      while (cursor < segments_.size() && segments_[cursor].t1 <= a) ++cursor;
      Vec3 inc = Vec3::Zero();
      for (size_t s = cursor; s < segments_.size() && segments_[s].t0 < tk; ++s) {
        inc += RotationIncrement(segments_[s], a, tk);
      }
      const double dt = tk - a;
      w = inc / dt;
      q = IntegrateGyroStep(q, w, dt);
    }
    m.omega.row(k) = w.transpose();
    m.q_wxyz.row(k) << q.w(), q.x(), q.y(), q.z();
    Vec3 p, acc;
    PositionAt(tk, &p, &acc);
    m.pos_enu.row(k) = p.transpose();
    m.acc_enu.row(k) = acc.transpose();
    m.specific_force.row(k) = (q.conjugate() * (acc - g_enu)).transpose();
    m.rest[k] = (w.isZero(0.0) && acc.isZero(0.0)) ? 1.0 : 0.0;
  }
  return m;
}

Quat RandomTableOrientation(const MotionParams& params, Rng* rng) {
  const double yaw = rng->Uniform(-kPi, kPi);
  const double roll = rng->Normal() * params.initial_tilt_std_deg * kDegToRad;
  const double pitch = rng->Normal() * params.initial_tilt_std_deg * kDegToRad;
  return QuatFromEulerZyx(roll, pitch, yaw);
}

}  // namespace mimu::sim
