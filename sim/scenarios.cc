#include "sim/scenarios.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "core/error.h"
#include "sim/random.h"

namespace mimu::sim {
namespace {

// Default number of mocap markers where a scenario simulates them (A, alignment).
constexpr int kDefaultMarkers = 4;
// Approach directions of a source moved over a table: elevation of the ray from the sensor.
constexpr double kApproachMinElevationDeg = -10.0;
constexpr double kApproachMaxElevationDeg = 30.0;
// Iron sources of region P2 lie below it (floor/table structure), E test (Section 3.5).
constexpr double kP2SourceElevationDeg = -60.0;
constexpr double kP2SourceElevationJitterDeg = 15.0;
constexpr double kP2SecondSourceElevationDeg = -40.0;
constexpr double kP2SecondSourceDistanceFactor = 1.3;
// Azimuth of the P2 sources from the P1→P2 direction, deg (one on each side of the line).
constexpr double kP2SourceMinAzimuthDeg = 20.0;
constexpr double kP2SourceMaxAzimuthDeg = 70.0;
// Tag mixed into the scenario-geometry stream so it differs from the MotionPlan's stream.
constexpr uint64_t kGeometryTag = 0x5EED;
// Minimum duration of a calibration rotation, s.
constexpr double kMinCalibrationMoveS = 0.8;

Vec3 DirectionFromAngles(double azimuth_rad, double elevation_rad) {
  return Vec3(std::cos(elevation_rad) * std::sin(azimuth_rad),
              std::cos(elevation_rad) * std::cos(azimuth_rad), std::sin(elevation_rad));
}

Vec3 RandomApproachDirection(Rng* rng) {
  const double az = rng->Uniform(0.0, 2.0 * kPi);
  const double el = rng->Uniform(kApproachMinElevationDeg, kApproachMaxElevationDeg) * kDegToRad;
  return DirectionFromAngles(az, el);
}

// The disturbance vector d (µT, ENU) that turns the clean field into the target field.
Vec3 TargetDisturbance(const EarthFieldParams& f, const DisturbanceTarget& t) {
  return FieldFromAngles(t.magnitude_ratio * f.magnitude_ut, f.dip_deg + t.dip_change_deg,
                         f.declination_deg + t.heading_change_deg) -
         EarthFieldEnu(f);
}

// The moment of a dipole on the ray from the sensor along u that produces the target field at
// the sensor from t.distance_m away (DisturbanceTarget).
Vec3 MomentForTarget(const EarthFieldParams& f, const DisturbanceTarget& t, const Vec3& u) {
  return DipoleMomentForField(TargetDisturbance(f, t), -u * t.distance_m);
}

void FillEventField(const MagneticEnvironment& env, const Vec3& pos, DisturbanceEvent* e) {
  const Vec3 h0 = env.earth_field_enu();
  const Vec3 h = env.FieldAt(pos, e->full_s);
  e->magnitude_ratio = h.norm() / h0.norm();
  e->dip_change_deg = DipDeg(h) - DipDeg(h0);
  e->heading_change_deg = WrapAngle((HeadingDeg(h) - HeadingDeg(h0)) * kDegToRad) * kRadToDeg;
}

// A source moved along a ray from `pos` in direction u: from far_m to near_m over approach_s
// starting at start_s, then either left there (kStays) or held for hold_s and taken back to
// far_m over retreat_s (kRetreats).
struct Approach {
  enum class End { kRetreats, kStays };
  std::string label;
  Vec3 moment_am2 = Vec3::Zero();
  Vec3 pos = Vec3::Zero();
  Vec3 u = Vec3::UnitX();
  double start_s = 0.0, approach_s = 0.0, near_m = 0.0, far_m = 0.0;
  End end = End::kRetreats;
  double hold_s = 0.0, retreat_s = 0.0;  ///< kRetreats only
};

// Adds the approaching source to env and returns its event.
DisturbanceEvent AddApproach(const Approach& a, MagneticEnvironment* env) {
  DipoleSource s;
  s.label = a.label;
  s.moment_am2 = a.moment_am2;
  s.anchor_enu_m = a.pos;
  s.direction_enu = a.u;
  const double t_full = a.start_s + a.approach_s;
  s.distance_keys = {{a.start_s, a.far_m}, {t_full, a.near_m}};
  DisturbanceEvent e;
  e.label = a.label;
  e.start_s = a.start_s;
  e.full_s = t_full;
  s.present_from_s = a.start_s;
  if (a.end == Approach::End::kStays) {
    e.release_s = e.end_s = std::numeric_limits<double>::infinity();
  } else {
    e.release_s = t_full + a.hold_s;
    e.end_s = e.release_s + a.retreat_s;
    s.distance_keys.emplace_back(e.release_s, a.near_m);
    s.distance_keys.emplace_back(e.end_s, a.far_m);
    s.present_until_s = e.end_s;
  }
  env->Add(s);
  return e;
}

void BuildA(const SimParams& p, Rng* geo, MotionPlan* plan) {
  const TestAParams& a = p.scenario.a;
  plan->Static(a.init_static_s);
  double t = 0.0;
  bool fast = geo->Uniform() < 0.5;
  while (t < a.motion_s - 1e-9) {
    const double dur = std::min(geo->Uniform(a.min_rotation_s, a.max_rotation_s), a.motion_s - t);
    plan->ManualRotation(dur, (fast ? a.fast_speed_dps : a.slow_speed_dps) * kDegToRad,
                         MotionPlan::Sway::kOn);
    fast = !fast;
    t += dur;
    if (t >= a.motion_s - 1e-9) break;
    const double hold = std::min(geo->Uniform(a.min_hold_s, a.max_hold_s), a.motion_s - t);
    plan->Static(hold);
    t += hold;
  }
  plan->Static(a.final_static_s);
}

// An approach to the sensor at P1 along a random ray whose source produces `target` at
// target.distance_m (the closest point); the caller sets the timing.
Approach TowardsSensor(const SimParams& p, const DisturbanceTarget& target, Rng* geo) {
  Approach a;
  a.pos = p.scenario.position_enu_m;
  a.u = RandomApproachDirection(geo);
  a.moment_am2 = MomentForTarget(p.field, target, a.u);
  a.near_m = target.distance_m;
  return a;
}

void BuildB(const SimParams& p, Rng* geo, MotionPlan* plan, MagneticEnvironment* env,
            std::vector<DisturbanceEvent>* events) {
  const TestBParams& b = p.scenario.b;
  const double cycle = b.approach_s + b.hold_s + b.retreat_s + b.pause_s;
  plan->Static(b.init_static_s + b.approaches * cycle + b.final_static_s);
  // One magnet: its moment gives the target field at the nominal closest distance.
  Approach a = TowardsSensor(p, b.peak, geo);
  a.approach_s = b.approach_s;
  a.far_m = b.far_distance_m;
  a.hold_s = b.hold_s;
  a.retreat_s = b.retreat_s;
  for (int i = 0; i < b.approaches; ++i) {
    a.label = "magnet approach " + std::to_string(i + 1);
    a.start_s = b.init_static_s + i * cycle;
    a.near_m = b.peak.distance_m * (1.0 + b.distance_spread * geo->Uniform());
    events->push_back(AddApproach(a, env));
  }
  for (auto& e : *events) FillEventField(*env, a.pos, &e);
}

void BuildC(const SimParams& p, Rng* geo, MotionPlan* plan, MagneticEnvironment* env,
            std::vector<DisturbanceEvent>* events) {
  const TestCParams& c = p.scenario.c;
  plan->Static(c.duration_s);
  Approach a = TowardsSensor(p, c.hold, geo);
  a.label = "iron object";
  a.start_s = c.onset_s;
  a.approach_s = c.approach_s;
  a.far_m = c.far_distance_m;
  a.end = Approach::End::kStays;
  events->push_back(AddApproach(a, env));
  FillEventField(*env, a.pos, &events->back());
}

void BuildD(const SimParams& p, Rng* geo, MotionPlan* plan, MagneticEnvironment* env,
            std::vector<DisturbanceEvent>* events) {
  const TestDParams& d = p.scenario.d;
  plan->Static(d.onset_s + d.approach_s + d.hold_s + d.retreat_s + d.final_static_s);
  Approach a = TowardsSensor(p, d.hold, geo);
  a.label = "small iron object";
  a.start_s = d.onset_s;
  a.approach_s = d.approach_s;
  a.far_m = d.far_distance_m;
  a.hold_s = d.hold_s;
  a.retreat_s = d.retreat_s;
  events->push_back(AddApproach(a, env));
  FillEventField(*env, a.pos, &events->back());
}

void BuildE(const SimParams& p, double rotation_s, Rng* geo, MotionPlan* plan,
            MagneticEnvironment* env, std::vector<DisturbanceEvent>* events) {
  const TestEParams& e = p.scenario.e;
  plan->Static(e.init_static_s);
  plan->MoveTo(e.p2_enu_m, e.move_s);
  plan->ManualRotation(rotation_s, e.speed_dps * kDegToRad, MotionPlan::Sway::kOn);
  plan->MoveTo(e.p1_enu_m, e.move_s);
  plan->Static(e.final_static_s);

  // Two static iron sources below P2 whose fields add up to the target at P2. They lie on the
  // far side of P2 as seen from P1 (on either side of the P1→P2 line), so the carry from P1 to
  // P2 does not pass closer to them than P2 itself.
  const Vec3 d = TargetDisturbance(p.field, e.at_p2);
  const Vec3 away = e.p2_enu_m - e.p1_enu_m;
  const double az_away = std::atan2(away.x(), away.y());
  const double side = geo->Uniform() < 0.5 ? -1.0 : 1.0;
  const double az1 =
      az_away + side * geo->Uniform(kP2SourceMinAzimuthDeg, kP2SourceMaxAzimuthDeg) * kDegToRad;
  const double az2 =
      az_away - side * geo->Uniform(kP2SourceMinAzimuthDeg, kP2SourceMaxAzimuthDeg) * kDegToRad;
  const double el1 =
      (kP2SourceElevationDeg + geo->Uniform(-1.0, 1.0) * kP2SourceElevationJitterDeg) * kDegToRad;
  const double el2 = kP2SecondSourceElevationDeg * kDegToRad;
  const Vec3 u1 = DirectionFromAngles(az1, el1), u2 = DirectionFromAngles(az2, el2);
  const double r1 = e.at_p2.distance_m, r2 = kP2SecondSourceDistanceFactor * r1;
  const double f2 = e.second_source_fraction;
  const Vec3 m1 = DipoleMomentForField((1.0 - f2) * d, -u1 * r1);
  const Vec3 m2 = DipoleMomentForField(f2 * d, -u2 * r2);
  int i = 0;
  for (const auto& [m, u, r] : {std::tuple(m1, u1, r1), std::tuple(m2, u2, r2)}) {
    DipoleSource s;
    s.label = "P2 iron source " + std::to_string(++i);
    s.moment_am2 = m;
    s.anchor_enu_m = e.p2_enu_m;
    s.direction_enu = u;
    s.distance_keys = {{0.0, r}};
    env->Add(s);
  }
  DisturbanceEvent ev;
  ev.label = "visit to P2";
  ev.start_s = e.init_static_s;
  ev.full_s = ev.start_s + e.move_s;
  ev.release_s = ev.full_s + rotation_s;
  ev.end_s = ev.release_s + e.move_s;
  FillEventField(*env, e.p2_enu_m, &ev);
  events->push_back(ev);
}

// Fibonacci-sphere directions: near-uniform coverage for any count.
std::vector<Vec3> FibonacciSphere(int n) {
  std::vector<Vec3> v;
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / n;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    v.emplace_back(r * std::cos(golden * i), r * std::sin(golden * i), z);
  }
  return v;
}

void BuildCalibration(const SimParams& p, const Quat& q0, Rng* geo, MotionPlan* plan) {
  const CalibrationScenarioParams& c = p.scenario.calibration;
  plan->Static(c.init_static_s);
  std::vector<Vec3> todo = FibonacciSphere(c.orientations);
  // The sensor-frame up direction; each hold puts a new direction up (greedy nearest-first
  // order keeps the moves short, like a person working round the sphere).
  Vec3 up = q0.conjugate() * Vec3::UnitZ();
  while (!todo.empty()) {
    auto best = std::min_element(todo.begin(), todo.end(), [&](const Vec3& a, const Vec3& b) {
      return a.dot(up) > b.dot(up);
    });
    const Vec3 target = *best;
    todo.erase(best);
    // Body rotation S with Sᵀ up = target (minimal swing), then a twist about the new up.
    const Quat swing = Quat::FromTwoVectors(target, up);
    const double twist = geo->Uniform(-1.0, 1.0) * c.max_twist_deg * kDegToRad;
    const Quat s = swing * QuatExp(target * twist);
    const Vec3 rotvec = QuatLog(s);
    plan->RotateBy(rotvec, MotionPlan::RotateDuration(rotvec.norm(), c.peak_speed_dps * kDegToRad,
                                                      kMinCalibrationMoveS));
    plan->Static(c.hold_s);
    up = target;
  }
  plan->Static(c.final_static_s);
}

void BuildAlignment(const SimParams& p, Rng* geo, MotionPlan* plan) {
  const AlignmentScenarioParams& a = p.scenario.alignment;
  plan->Static(a.init_static_s);
  for (int r = 0; r < a.repeats; ++r) {
    for (int i = 0; i < 3; ++i) {
      const Vec3 axis = QuatExp(geo->NormalVec3(a.axis_jitter_deg * kDegToRad)) * Vec3::Unit(i);
      plan->Oscillate(axis, a.amplitude_deg * kDegToRad, a.frequency_hz, a.cycles);
      plan->Static(a.hold_s);
    }
  }
}

// Appends the scenario's motion and magnetic sources to plan and env.
void BuildScenario(Scenario scenario, const SimParams& p, const Quat& q0, Rng* geo,
                   MotionPlan* plan, MagneticEnvironment* env,
                   std::vector<DisturbanceEvent>* events) {
  switch (scenario) {
    case Scenario::kA:
      return BuildA(p, geo, plan);
    case Scenario::kB:
      return BuildB(p, geo, plan, env, events);
    case Scenario::kC:
      return BuildC(p, geo, plan, env, events);
    case Scenario::kD:
      return BuildD(p, geo, plan, env, events);
    case Scenario::kE10:
    case Scenario::kE30:
    case Scenario::kE60:
      return BuildE(p, InfoOf(scenario).e_rotation_s, geo, plan, env, events);
    case Scenario::kCalibration:
      return BuildCalibration(p, q0, geo, plan);
    case Scenario::kAlignment:
      return BuildAlignment(p, geo, plan);
  }
}

// The truth trajectory: q_ES and gyro bias at the IMU timestamps plus the true field in the
// IMU frame, the disturbance flag, the position and the rest flag (SimOutput::truth).
Trajectory TruthTrajectory(const TrueMotion& mo, const MatX3& field_sensor, const VecX& disturbed,
                           const MatX3& gyr_bias) {
  Trajectory tr;
  tr.t = mo.t;
  tr.q_wxyz = mo.q_wxyz;
  tr.gyr_bias = gyr_bias;
  tr.extra.Set("mag_true_x", field_sensor.col(0));
  tr.extra.Set("mag_true_y", field_sensor.col(1));
  tr.extra.Set("mag_true_z", field_sensor.col(2));
  tr.extra.Set("mag_disturbed", disturbed);
  tr.extra.Set("pos_x", mo.pos_enu.col(0));
  tr.extra.Set("pos_y", mo.pos_enu.col(1));
  tr.extra.Set("pos_z", mo.pos_enu.col(2));
  tr.extra.Set("rest", mo.rest);
  return tr;
}

}  // namespace

SimParams DefaultSimParams(Scenario scenario) {
  SimParams p;
  if (InfoOf(scenario).default_markers) p.mocap.num_markers = kDefaultMarkers;
  return p;
}

void CheckSimParams(const SimParams& p) {
  // Single-field ranges are declared in the Visit() lists; only relations between fields here.
  io::CheckParams(p, "params");
  if (!(p.mocap.gap_max_s >= p.mocap.gap_min_s)) {
    throw Error("params.mocap: key 'gap_max_s' must be >= gap_min_s");
  }
}

SimOutput RunScenario(Scenario scenario, uint64_t seed, double duration_s) {
  return RunScenario(scenario, seed, DefaultSimParams(scenario), duration_s);
}

SimOutput RunScenario(Scenario scenario, uint64_t seed, const SimParams& p, double duration_s) {
  CheckSimParams(p);
  const uint64_t tag = HashTag(ScenarioName(scenario));
  Rng geo(seed, Stream::kMotion, tag ^ kGeometryTag);
  const Vec3 start = IsTestE(scenario) ? p.scenario.e.p1_enu_m : p.scenario.position_enu_m;
  const Quat q0 = RandomTableOrientation(p.motion, &geo);

  MotionPlan plan(p.motion, start, seed, tag);
  MagneticEnvironment env(p.field);
  std::vector<DisturbanceEvent> events;
  BuildScenario(scenario, p, q0, &geo, &plan, &env, &events);

  const double duration = duration_s > 0.0 ? duration_s : plan.duration();
  SimOutput out;
  out.scenario = scenario;
  out.seed = seed;
  out.params = p;
  out.motion = plan.Sample(p.rate_hz, duration, q0);
  const TrueMotion& mo = out.motion;
  const int n = mo.size();
  if (n < 2) throw Error("duration " + std::to_string(duration) + " s gives fewer than 2 samples");
  for (auto& e : events) {
    if (!std::isfinite(e.release_s)) e.release_s = e.end_s = mo.t[n - 1];
  }
  out.events = events;
  out.dipoles = env.dipoles();

  // True local field in the IMU frame and the disturbance flag.
  MatX3 field_sensor(n, 3);
  VecX disturbed(n);
  const double flag_threshold = p.scenario.disturbed_flag_fraction * p.field.magnitude_ut;
  for (int k = 0; k < n; ++k) {
    const Vec3 pos = mo.pos_enu.row(k).transpose();
    const Vec3 d = env.DisturbanceAt(pos, mo.t[k]);
    const Vec3 h = env.earth_field_enu() + d;
    field_sensor.row(k) = (mo.q(k).conjugate() * h).transpose();
    disturbed[k] = d.norm() > flag_threshold ? 1.0 : 0.0;
  }

  out.sensor_errors = DrawSensorErrors(p.sensor, seed);
  MatX3 gyr_bias;
  out.imu = SimulateImu(p.sensor, out.sensor_errors, mo.t, mo.omega, mo.specific_force,
                        field_sensor, seed, tag, &gyr_bias);
  out.mocap_setup = DrawMocapSetup(p.mocap, seed);
  out.mocap = SimulateMocap(p.mocap, out.mocap_setup, mo, plan, seed, tag);
  out.true_calibration = out.sensor_errors.Correction(p.field);
  out.true_alignment = out.mocap_setup.alignment;
  out.truth = TruthTrajectory(mo, field_sensor, disturbed, gyr_bias);
  return out;
}

}  // namespace mimu::sim
