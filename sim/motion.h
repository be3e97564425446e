// True motion of the simulated sensor: a timeline of segments (static holds, manual-like random
// rotations with hand sway, single-axis rotations, rotations about given axes, min-jerk
// translations between positions), sampled into orientation, angular velocity, position,
// acceleration and specific force at the IMU timestamps.
//
// The angular velocity is generated first and the orientation is its integral in the toolkit's
// sequence convention (core/conventions.h): gyro sample k is the body-frame rate over
// (t_{k-1}, t_k] and q_k = IntegrateGyroStep(q_{k-1}, ω_k, t_k − t_{k-1}). A noise-free gyro
// therefore integrates exactly to the truth. Between samples the true orientation is
// q(t) = q_{k-1} ⊗ Exp(ω_k (t − t_{k-1})) (OrientationAt), which the mocap model samples.
//
// Position is analytic (min-jerk moves plus a smooth hand sway), so the linear acceleration is
// its exact second derivative and the specific force is f_S = R_ES^T (a_E − g_E).
#ifndef MIMU_SIM_MOTION_H_
#define MIMU_SIM_MOTION_H_

#include <array>
#include <vector>

#include "core/conventions.h"
#include "core/params.h"
#include "core/types.h"
#include "sim/random.h"

namespace mimu::sim {

/// Shape of the manual-like motions. Defaults describe a hand-held sensor (Fan et al. 2018,
/// Section 3.1: "rotated manually"); speeds are set per segment by the scenario.
struct MotionParams {
  /// Number of random sinusoids per manual rotation segment (more = less periodic). Default 4.
  int rotation_harmonics = 4;
  /// Frequency band of those sinusoids, Hz. Hand rotations are mostly below 1 Hz. 0.15–0.9.
  double rotation_min_frequency_hz = 0.15;
  double rotation_max_frequency_hz = 0.9;
  /// Fade-in/out of a manual rotation (and its sway), s: rates and accelerations start and end
  /// at zero, so static holds join smoothly. Default 0.5 s.
  double ramp_s = 0.5;
  /// Per-axis amplitude of the hand sway added to manual rotations, m. 2 cm with 0.4–1.2 Hz
  /// gives peak linear accelerations of ~0.1–1 m/s², typical of hand-held motion.
  double sway_amplitude_m = 0.02;
  double sway_min_frequency_hz = 0.4;
  double sway_max_frequency_hz = 1.2;
  /// Initial attitude spread (sensor lying on a table), deg, per roll/pitch axis. Default 3°.
  double initial_tilt_std_deg = 3.0;

  template <class V>
  void Visit(V& v) {
    v("rotation_harmonics", &rotation_harmonics, io::Closed(1, 8));
    v("rotation_min_frequency_hz", &rotation_min_frequency_hz);
    v("rotation_max_frequency_hz", &rotation_max_frequency_hz);
    v("ramp_s", &ramp_s);
    v("sway_amplitude_m", &sway_amplitude_m);
    v("sway_min_frequency_hz", &sway_min_frequency_hz);
    v("sway_max_frequency_hz", &sway_max_frequency_hz);
    v("initial_tilt_std_deg", &initial_tilt_std_deg);
  }
};

/// The sampled truth. Row k is at t_k; omega row k is the body-frame rate over (t_{k-1}, t_k]
/// (row 0 is the rate before the start, zero since every plan starts static).
struct TrueMotion {
  VecX t;                ///< s, t_k = k / rate
  MatX4 q_wxyz;          ///< q_ES rows [w, x, y, z]
  MatX3 omega;           ///< rad/s, sensor frame
  MatX3 pos_enu;         ///< m
  MatX3 acc_enu;         ///< linear acceleration, m/s², ENU
  MatX3 specific_force;  ///< m/s², sensor frame: R_ES^T (a_E − g_E)
  VecX rest;             ///< 1 where rate and acceleration are exactly zero (static hold)

  int size() const { return static_cast<int>(t.size()); }
  Quat q(int k) const { return Quat(q_wxyz(k, 0), q_wxyz(k, 1), q_wxyz(k, 2), q_wxyz(k, 3)); }
  /// Exact true orientation at any time (piecewise-constant rate between samples); the first
  /// and last orientation outside the sampled span (the sensor is held still there).
  Quat OrientationAt(double t) const;
};

/// A timeline of motion segments, appended in order. The plan knows its base position exactly
/// (moves end on their target); orientations are known only after Sample(), except that a plan
/// built from RotateBy/Oscillate/Static segments only ends where the caller computes it.
class MotionPlan {
 public:
  MotionPlan(const MotionParams& params, const Vec3& start_pos_enu, uint64_t seed, uint64_t tag);

  double duration() const { return end_time_; }
  const Vec3& current_position() const { return base_pos_; }

  /// Hand sway of a manual rotation: small translations of the hand while it rotates
  /// (MotionParams sway_*), which move the sensor through a field gradient.
  enum class Sway { kOff, kOn };

  /// Holds still for `duration_s`.
  void Static(double duration_s);
  /// Manual-like rotation: a sum of random sinusoids per axis (MotionParams band) with RMS
  /// angular speed `rms_speed_rad_s`, faded in and out; with or without hand sway.
  void ManualRotation(double duration_s, double rms_speed_rad_s, Sway sway);
  /// Rotation by a body-frame rotation vector with a minimum-jerk angle profile (zero rate and
  /// angular acceleration at both ends): q_end = q_start ⊗ Exp(rotvec_body).
  void RotateBy(const Vec3& rotvec_body, double duration_s);
  /// Duration for a RotateBy of `angle_rad` whose peak rate is `peak_rate_rad_s` (the
  /// minimum-jerk peak is 15/8 of the mean rate), at least `min_s`.
  static double RotateDuration(double angle_rad, double peak_rate_rad_s, double min_s);
  /// Oscillation about a body axis: θ(τ) = A W(τ) sin(2π f τ), W a smooth window; the net
  /// rotation is zero. Used for the alignment procedure (rotations about ~orthogonal axes).
  void Oscillate(const Vec3& axis_body, double amplitude_rad, double frequency_hz, int cycles);
  /// Minimum-jerk translation from the current position to `target_enu_m`, orientation fixed.
  void MoveTo(const Vec3& target_enu_m, double duration_s);

  /// Position and linear acceleration (ENU) at any time, exact.
  void PositionAt(double t, Vec3* pos, Vec3* acc) const;

  /// Samples the plan at t_k = k / rate_hz, k = 0 .. round(duration_s · rate_hz), starting from
  /// q0 (the plan is extended with a static hold beyond its end, or truncated).
  TrueMotion Sample(double rate_hz, double duration_s, const Quat& q0) const;

 private:
  enum class Kind { kStatic, kManual, kRotateBy, kOscillate, kMove };
  static constexpr int kMaxHarmonics = 8;
  struct Segment {
    Kind kind = Kind::kStatic;
    double t0 = 0.0, t1 = 0.0;
    Vec3 pos_from = Vec3::Zero(), pos_to = Vec3::Zero();
    // Single-axis segments (kRotateBy: total angle; kOscillate: amplitude and frequency).
    Vec3 axis = Vec3::UnitX();
    double angle = 0.0, frequency = 0.0, ramp = 0.0;
    // Manual rotation: ω(τ) = W(τ) Σ_j c_j sin(2π f_j τ + φ_j).
    int harmonics = 0;
    std::array<Vec3, kMaxHarmonics> coeff{};
    std::array<double, kMaxHarmonics> freq{}, phase{};
    bool sway = false;
    Vec3 sway_amp = Vec3::Zero(), sway_freq = Vec3::Zero(), sway_phase = Vec3::Zero();
  };

  void Append(const Segment& s);
  /// Body-frame rotation vector of segment s over [a, b] (clipped to the segment).
  static Vec3 RotationIncrement(const Segment& s, double a, double b);
  static void SegmentPosition(const Segment& s, double t, Vec3* pos, Vec3* acc);
  int SegmentIndex(double t) const;

  MotionParams params_;
  Rng rng_;
  std::vector<Segment> segments_;
  double end_time_ = 0.0;
  Vec3 base_pos_;
};

/// A random initial orientation of a sensor lying on a table: uniform yaw, roll and pitch
/// N(0, initial_tilt_std_deg).
Quat RandomTableOrientation(const MotionParams& params, Rng* rng);

}  // namespace mimu::sim

#endif  // MIMU_SIM_MOTION_H_
