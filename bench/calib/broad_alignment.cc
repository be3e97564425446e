// Issue 14's BROAD figures for the IMU <-> mocap alignment (calib::AlignMocap, default params).
//
// Unmodified: each trial's optical reference (opt_quat, q_earth_imu on the IMU timestamps, NaN
// gaps) is taken as a mocap log on the IMU clock, so its "mocap world" is the dataset's earth
// frame and its "marker" is the dataset's IMU frame. What the tool finds there is how well the
// dataset itself is aligned: body rotation, time offset τ (t_mocap = t_imu + τ), world tilt and
// heading (the magnetometer is not perfectly calibrated: the heading is only indicative).
//
// Modified: the same reference rotated by a known body rotation and delayed by a known offset,
// resampled at 120 Hz on the mocap's own clock, so the tool has to recover both relative to its
// own estimate on the unmodified trial. Derivation (frames as core/types.h):
//   unmodified  q_earth_imu(t) = W ⊗ q_u(t + τ_u) ⊗ B_u*           (W = q_earth_mocap)
//   modified    q_m(t_m) = q_u(t_m − D) ⊗ K                         (K = q_marker_marker')
//   ⇒ q_u(t + τ_u) = q_m(t + τ_u + D) ⊗ K*, so
//      q_earth_imu(t) = W ⊗ q_m(t + τ_u + D) ⊗ (B_u ⊗ K)*:
//   B_m = B_u ⊗ K and τ_m = τ_u + D, W unchanged. The body error is the angle of
//   B_m,est* ⊗ (B_u,est ⊗ K); the time error τ_m,est − τ_u,est − D.
// --sanity checks that composition on the simulated alignment scenario (where B is known and
// far from identity, so K ⊗ B and B ⊗ K differ) and runs a zero modification on every trial.
// --write-dir writes each modified trial as <trial>/IMU.csv (the raw BROAD IMU), MOCAP.csv and
// modification.json (K, D, the unmodified estimate and the alignment expected from the CLI),
// and checks that the files read back give the in-memory estimate.
//
// --timing: median wall time of AlignMocap on 100 000 simulated IMU samples (issue 14: under
// 1 s), with the time of its public stages.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "calib/alignment.h"
#include "core/io/broad_mat.h"
#include "core/io/csv.h"
#include "core/io/json_io.h"
#include "core/signal.h"
#include "eval/broad_runner.h"
#include "eval/data_paths.h"
#include "eval/metrics.h"
#include "eval/tables.h"
#include "sim/scenario_id.h"
#include "sim/scenarios.h"

namespace {

using mimu::ImuLog;
using mimu::MocapLog;
using mimu::Quat;
using mimu::Trajectory;
using mimu::Vec3;
using mimu::calib::AlignmentParams;
using mimu::calib::AlignmentResult;
using mimu::eval::FormatNumber;

/// The known modification: K = 20° about normalise(1, −2, 0.5) (an axis in no symmetry plane of
/// the IMU), and a delay D of 37.3 ms (not a multiple of either sample interval).
constexpr double kKnownAngleDeg = 20.0;
const Vec3 kKnownAxis = Vec3(1.0, -2.0, 0.5).normalized();
constexpr double kKnownDelayS = 0.0373;
/// Rate of the modified mocap log, Hz (a common optical rate; BROAD's IMU runs at ≈ 285.7).
constexpr double kMocapRateHz = 120.0;
/// Issue 14's recovery tolerances: body rotation, deg; time offset, ms.
constexpr double kPassBodyDeg = 0.2;
constexpr double kPassTimeMs = 2.0;
/// --timing: IMU samples (issue 14: "100 000 samples under 1 s"), IMU rate (Hz), runs.
constexpr int kTimingSamples = 100000;
constexpr double kTimingImuRateHz = 100.0;
constexpr int kTimingRuns = 5;
constexpr double kTimingTargetS = 1.0;

double Ms(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

double AngleDeg(const Quat& q) { return mimu::QuatLog(q).norm() * mimu::kRadToDeg; }

/// Heading of a world rotation, deg: the twist about the earth z axis, 2·atan2(z, w) (the
/// BROAD heading angle, signed).
double HeadingDeg(const Quat& q) {
  const double s = q.w() < 0 ? -1.0 : 1.0;
  return mimu::WrapAngle(2.0 * std::atan2(s * q.z(), s * q.w())) * mimu::kRadToDeg;
}

/// The tool's excitation criterion (the condition of its "is weak" warning).
bool EnoughRotation(const AlignmentResult& r, const AlignmentParams& p) {
  return r.body.principal_rad_s[2] >= p.body.min_excitation_ratio * r.body.principal_rad_s[0];
}

/// An orientation on its timestamps as a quaternion-only mocap log.
MocapLog AsMocap(const Trajectory& q) {
  MocapLog m;
  m.t = q.t;
  m.q_wxyz = q.q_wxyz;
  return m;
}

/// The modified mocap: q_m(t_m) = q(t_m − delay) ⊗ K on the grid t_start + j / rate_hz (up to
/// the end of q plus the delay), slerp between q's samples; q's gaps and the first frames
/// before q starts stay NaN. rate_hz <= 0: q's own timestamps (no resampling).
MocapLog ModifiedMocap(const Trajectory& q, const Quat& k, double delay_s, double rate_hz,
                       double t_start) {
  Trajectory src;
  src.t = q.t;
  src.q_wxyz = q.q_wxyz;
  src.gyr_bias.resize(0, 3);
  mimu::VecX t_m;
  if (rate_hz > 0) {
    const double t_end = q.t[q.size() - 1] + delay_s;
    const int n = static_cast<int>(std::floor((t_end - t_start) * rate_hz)) + 1;
    t_m.resize(n);
    for (int j = 0; j < n; ++j) t_m[j] = t_start + j / rate_hz;
  } else {
    t_m = q.t;
  }
  const Trajectory r = mimu::ResampleOrientation(src, (t_m.array() - delay_s).matrix());
  MocapLog m;
  m.t = t_m;
  m.q_wxyz = r.q_wxyz;
  for (int j = 0; j < m.size(); ++j) {
    if (m.q_wxyz.row(j).hasNaN()) continue;
    const Quat qm = (r.q(j) * k).normalized();
    m.q_wxyz.row(j) << qm.w(), qm.x(), qm.y(), qm.z();
  }
  return m;
}

struct Run {
  bool ok = false;
  std::string error;
  AlignmentResult r;
  double ms = 0.0;      ///< wall time of AlignMocap, ms
  double cpu_ms = 0.0;  ///< process CPU time during it (all threads), ms
};

Run Align(const ImuLog& imu, const MocapLog& mocap, const AlignmentParams& p = {}) {
  Run run;
  try {
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    run.r = mimu::calib::AlignMocap(imu, mocap, p);
    run.cpu_ms = 1e3 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    run.ms = Ms(t0);
    run.ok = true;
  } catch (const std::exception& e) {
    run.error = e.what();
  }
  return run;
}

/// Recovery of a known modification (K, D) relative to the unmodified estimate.
struct Recovery {
  double body_deg = 0.0;        ///< angle of B_m,est* ⊗ (B_u,est ⊗ K)
  double time_ms = 0.0;         ///< τ_m,est − τ_u,est − D
  double world_tilt_deg = 0.0;  ///< inclination part of W_m,est ⊗ W_u,est*
};

Recovery Recover(const AlignmentResult& u, const AlignmentResult& m, const Quat& k,
                 double delay_s) {
  Recovery rec;
  const Quat expected = u.alignment.q_imu_marker * k;
  rec.body_deg = AngleDeg(m.alignment.q_imu_marker.conjugate() * expected);
  rec.time_ms = 1e3 * (m.alignment.time_offset_s - u.alignment.time_offset_s - delay_s);
  rec.world_tilt_deg =
      mimu::eval::ErrorAngles(m.alignment.q_earth_mocap, u.alignment.q_earth_mocap).inclination *
      mimu::kRadToDeg;
  return rec;
}

std::string Vec(const Vec3& v, double scale, int decimals) {
  return FormatNumber(scale * v.x(), decimals) + " " + FormatNumber(scale * v.y(), decimals) + " " +
         FormatNumber(scale * v.z(), decimals);
}

double MedianOf(std::vector<double> x) { return x.empty() ? NAN : mimu::Median(std::move(x)); }
double MaxOf(const std::vector<double>& x) {
  return x.empty() ? NAN : *std::max_element(x.begin(), x.end());
}

/// The tool's warnings as "label: warning" lines.
void AddWarnings(const std::string& label, const AlignmentResult& r,
                 std::vector<std::string>* notes) {
  for (const std::string& w : r.body.warnings) notes->push_back(label + ": " + w);
  for (const std::string& w : r.world.warnings) notes->push_back(label + ": " + w);
}

std::string Printf(const char* fmt, double a, double b) {
  char buf[128];
  std::snprintf(buf, sizeof(buf), fmt, a, b);
  return buf;
}

// ---------------------------------------------------------------------------------------------
// BROAD trials.

int RunBroadTrials(const std::string& dir, const std::string& filter, const std::string& write_dir,
                   bool sanity) {
  const Quat k(Eigen::AngleAxisd(kKnownAngleDeg * mimu::kDegToRad, kKnownAxis));
  const AlignmentParams params;
  std::printf(
      "Modification: K = %.1f° about [%.4f %.4f %.4f], delay D = %.1f ms, mocap at %.0f Hz "
      "(slerp) from the first IMU timestamp\n\n",
      kKnownAngleDeg, kKnownAxis.x(), kKnownAxis.y(), kKnownAxis.z(), 1e3 * kKnownDelayS,
      kMocapRateHz);

  mimu::eval::TextTable unmod({"trial", "samples", "body°", "rotvec° x y z", "σrot° x y z", "τ ms",
                               "σ ms", "τ samples", "tilt°", "from", "heading°",
                               "bias mrad/s x y z", "resid rad/s", "corr", "excit", "warn", "ms"});
  mimu::eval::TextTable mod({"trial", "body err°", "τ err ms", "τ_m ms", "coarse ms", "tilt Δ°",
                             "excit", "enough rot", "pass", "ms"});
  mimu::eval::TextTable zero(
      {"trial", "identity body°", "identity τ ms", "120 Hz body°", "120 Hz τ ms"});
  std::vector<std::string> notes;
  std::vector<double> body_err, time_err, ms_unmod;
  int enough = 0, passed = 0, passed_all = 0, trials = 0;

  for (const std::string& path : mimu::eval::ListBroadTrials(dir)) {
    if (!filter.empty() &&
        std::filesystem::path(path).filename().string().find(filter) == std::string::npos)
      continue;
    ++trials;
    const mimu::io::BroadTrial trial = mimu::io::ReadBroadMat(path);
    const ImuLog& imu = trial.imu;
    const double rate = trial.sampling_rate_hz;

    const Run u = Align(imu, AsMocap(trial.reference), params);
    if (!u.ok) {
      unmod.AddRow({trial.name, "refused: " + u.error});
      mod.AddRow({trial.name, "no unmodified estimate"});
      continue;
    }
    const auto& b = u.r.body;
    const auto& w = u.r.world;
    const Vec3 rotvec = mimu::QuatLog(u.r.alignment.q_imu_marker) * mimu::kRadToDeg;
    const double tau = u.r.alignment.time_offset_s;
    ms_unmod.push_back(u.ms);
    const double excit = b.principal_rad_s[2] / b.principal_rad_s[0];
    unmod.AddRow({trial.name, std::to_string(imu.size()), FormatNumber(rotvec.norm(), 3),
                  Vec(rotvec, 1.0, 3), Vec(b.rotation_std_deg, 1.0, 3), FormatNumber(1e3 * tau, 3),
                  FormatNumber(1e3 * b.time_offset_std_s, 3), FormatNumber(tau * rate, 3),
                  FormatNumber(w.tilt_deg, 3), w.tilt_from == "rest" ? "rest" : "mean f",
                  w.heading_estimated ? FormatNumber(HeadingDeg(w.q_earth_mocap), 2) : "-",
                  Vec(b.gyro_bias_rad_s, 1e3, 2), FormatNumber(b.residual_rms_rad_s, 4),
                  FormatNumber(b.coarse_correlation, 3), FormatNumber(excit, 3),
                  std::to_string(b.warnings.size() + w.warnings.size()), FormatNumber(u.ms, 0)});
    AddWarnings(trial.name + " unmodified", u.r, &notes);

    const MocapLog mocap_m =
        ModifiedMocap(trial.reference, k, kKnownDelayS, kMocapRateHz, imu.t[0]);
    const Run m = Align(imu, mocap_m, params);
    if (!write_dir.empty()) {
      const std::filesystem::path out = std::filesystem::path(write_dir) / trial.name;
      std::filesystem::create_directories(out);
      mimu::io::WriteImuCsv((out / "IMU.csv").string(), imu);
      mimu::io::WriteMocapCsv((out / "MOCAP.csv").string(), mocap_m);
      // What the CLI should recover: the unmodified estimate composed with the modification.
      mimu::Alignment expected = u.r.alignment;
      expected.q_imu_marker = (u.r.alignment.q_imu_marker * k).normalized();
      expected.time_offset_s = tau + kKnownDelayS;
      mimu::io::Json j;
      j["q_marker_marker_known_wxyz"] = mimu::io::QuatToJson(k);
      j["delay_s"] = kKnownDelayS;
      j["mocap_rate_hz"] = kMocapRateHz;
      j["unmodified_estimate"] = mimu::io::ToJson(u.r.alignment);
      j["expected"] = mimu::io::ToJson(expected);
      j["tolerance_body_deg"] = kPassBodyDeg;
      j["tolerance_time_ms"] = kPassTimeMs;
      mimu::io::WriteJsonFile((out / "modification.json").string(), j);
      // The files must reproduce the in-memory figure (text round trip of t and q).
      const Run f = Align(mimu::io::ReadImuCsv((out / "IMU.csv").string()),
                          mimu::io::ReadMocapCsv((out / "MOCAP.csv").string()), params);
      if (f.ok && m.ok) {
        notes.push_back(
            trial.name + " files read back: " +
            Printf("body %.2g°, τ %+.2g ms from the in-memory estimate",
                   AngleDeg(f.r.alignment.q_imu_marker.conjugate() * m.r.alignment.q_imu_marker),
                   1e3 * (f.r.alignment.time_offset_s - m.r.alignment.time_offset_s)));
      } else {
        notes.push_back(trial.name + " files read back: " +
                        (f.ok ? std::string("in-memory run refused") : f.error));
      }
    }
    if (!m.ok) {
      mod.AddRow({trial.name, "refused: " + m.error});
      continue;
    }
    const Recovery rec = Recover(u.r, m.r, k, kKnownDelayS);
    const bool ok_rot = EnoughRotation(u.r, params) && EnoughRotation(m.r, params);
    const bool pass = rec.body_deg <= kPassBodyDeg && std::abs(rec.time_ms) <= kPassTimeMs;
    if (ok_rot) {
      ++enough;
      body_err.push_back(rec.body_deg);
      time_err.push_back(std::abs(rec.time_ms));
      if (pass) ++passed;
    }
    if (pass) ++passed_all;
    const auto& bm = m.r.body;
    mod.AddRow({trial.name, FormatNumber(rec.body_deg, 4), FormatNumber(rec.time_ms, 3),
                FormatNumber(1e3 * m.r.alignment.time_offset_s, 3),
                FormatNumber(1e3 * bm.coarse_offset_s, 1), FormatNumber(rec.world_tilt_deg, 3),
                FormatNumber(bm.principal_rad_s[2] / bm.principal_rad_s[0], 3),
                ok_rot ? "yes" : "no", pass ? "pass" : "FAIL", FormatNumber(m.ms, 0)});
    AddWarnings(trial.name + " modified", m.r, &notes);

    if (sanity) {
      // Zero modification (K = I, D = 0): on the reference's own timestamps the input is the
      // unmodified log itself (must give 0); at 120 Hz it shows what resampling alone costs.
      const Run z0 = Align(imu, ModifiedMocap(trial.reference, Quat::Identity(), 0.0, 0.0, 0.0));
      const Run z1 =
          Align(imu, ModifiedMocap(trial.reference, Quat::Identity(), 0.0, kMocapRateHz, imu.t[0]));
      std::vector<std::string> row = {trial.name};
      for (const Run* z : {&z0, &z1}) {
        if (!z->ok) {
          row.insert(row.end(), {"refused", "-"});
          continue;
        }
        const Recovery rz = Recover(u.r, z->r, Quat::Identity(), 0.0);
        char buf[2][32];
        std::snprintf(buf[0], sizeof(buf[0]), "%.3g", rz.body_deg);
        std::snprintf(buf[1], sizeof(buf[1]), "%+.3g", rz.time_ms);
        row.insert(row.end(), {buf[0], buf[1]});
      }
      zero.AddRow(row);
    }
  }
  if (trials == 0) {
    std::printf("no trial in %s matches '%s'\n", dir.c_str(), filter.c_str());
    return 1;
  }
  std::printf(
      "\nUnmodified (opt_quat as the mocap on the IMU clock; t_mocap = t_imu + τ; rotvec: "
      "q_imu_marker; σ: the tool's standard errors; tilt/heading: q_earth_mocap, from the raw "
      "accelerometer/magnetometer; excit: weakest/strongest principal RMS rate)\n%s",
      unmod.Format().c_str());
  std::printf(
      "\nModified (K, D applied, %.0f Hz) against the unmodified estimate ⊗ K and τ_u + D "
      "(pass: body ≤ %.1f°, |τ| ≤ %.0f ms; enough rot: no excitation warning on either run)\n%s",
      kMocapRateHz, kPassBodyDeg, kPassTimeMs, mod.Format().c_str());
  std::printf("\nWarnings from the tool%s: %s\n", write_dir.empty() ? "" : " and file checks",
              notes.empty() ? "none" : "");
  for (const std::string& n : notes) std::printf("  %s\n", n.c_str());
  if (sanity) {
    std::printf(
        "\nSanity: zero modification (K = I, D = 0) against the unmodified estimate; identity: "
        "the unmodified log itself; 120 Hz: resampled only\n%s",
        zero.Format().c_str());
  }
  std::printf(
      "\nSummary over %d trials with enough rotation (of %d): body error median %.4f° max "
      "%.4f°; |time error| median %.3f ms max %.3f ms; %d of %d pass (%d of %d trials overall); "
      "AlignMocap on the unmodified trials: median %.0f ms\n",
      enough, trials, MedianOf(body_err), MaxOf(body_err), MedianOf(time_err), MaxOf(time_err),
      passed, enough, passed_all, trials, MedianOf(ms_unmod));
  if (!write_dir.empty()) {
    std::printf("wrote <trial>/IMU.csv, MOCAP.csv, modification.json under %s\n",
                write_dir.c_str());
  }
  return 0;
}

// ---------------------------------------------------------------------------------------------
// Composition check on the simulator, where the body rotation B is known and not near identity.

void RunSimSanity() {
  const Quat k(Eigen::AngleAxisd(kKnownAngleDeg * mimu::kDegToRad, kKnownAxis));
  const mimu::sim::SimOutput sim = mimu::sim::RunScenario(mimu::sim::Scenario::kAlignment, 1);
  const ImuLog imu = sim.true_calibration.Apply(sim.imu);
  AlignmentParams p;
  p.orientation_from = mimu::calib::OrientationSource::kQuaternions;
  const Trajectory q = mimu::calib::MocapOrientation(sim.mocap, p.orientation_from);
  // Delayed and rotated on the mocap's own timestamps (the simulated mocap already has its own
  // clock and rate).
  const MocapLog mocap_m = ModifiedMocap(q, k, kKnownDelayS, 0.0, 0.0);
  const Run u = Align(imu, sim.mocap, p), m = Align(imu, mocap_m, p);
  std::printf("\nSanity on the simulated alignment scenario (seed 1, mocap quaternions):\n");
  if (!u.ok || !m.ok) {
    std::printf("  refused: %s%s\n", u.error.c_str(), m.error.c_str());
    return;
  }
  const mimu::Alignment& tru = sim.true_alignment;
  const Quat b = tru.q_imu_marker;
  // The offset-only fit puts τ at the log's centre: a drift ε shifts it by ε·t_centre.
  const double t_mid = 0.5 * (imu.t[0] + imu.t[imu.size() - 1]);
  std::printf(
      "  true body rotation B: %.3f°; true drift %.2f ppm, not estimated here, so τ is expected "
      "off by ε·t_centre = %+.3f ms\n",
      AngleDeg(b), tru.clock_drift_ppm, 1e3 * tru.clock_drift_ppm * 1e-6 * t_mid);
  std::printf("  unmodified: body error %.4f°, τ error %+.3f ms\n",
              AngleDeg(u.r.alignment.q_imu_marker.conjugate() * b),
              1e3 * (u.r.alignment.time_offset_s - tru.time_offset_s));
  const Quat bm = m.r.alignment.q_imu_marker;
  std::printf(
      "  modified against B ⊗ K: %.4f° (the derivation); against K ⊗ B: %.4f° (wrong order)\n",
      AngleDeg(bm.conjugate() * (b * k)), AngleDeg(bm.conjugate() * (k * b)));
  std::printf("  modified τ − τ_true − D: %+.3f ms\n",
              1e3 * (m.r.alignment.time_offset_s - tru.time_offset_s - kKnownDelayS));
  const Recovery rec = Recover(u.r, m.r, k, kKnownDelayS);
  std::printf("  the bench's check (against the unmodified estimate): body %.4f°, τ %+.3f ms\n",
              rec.body_deg, rec.time_ms);
}

// ---------------------------------------------------------------------------------------------
// Runtime on 100 000 samples.

void RunTiming() {
  mimu::sim::SimParams sp = mimu::sim::DefaultSimParams(mimu::sim::Scenario::kAlignment);
  sp.rate_hz = kTimingImuRateHz;
  auto& a = sp.scenario.alignment;
  const double block_s = 3.0 * (a.cycles / a.frequency_hz + a.hold_s);
  const double duration_s = (kTimingSamples - 1) / kTimingImuRateHz;
  a.repeats = static_cast<int>(std::ceil((duration_s - a.init_static_s) / block_s));
  const mimu::sim::SimOutput sim =
      mimu::sim::RunScenario(mimu::sim::Scenario::kAlignment, 1, sp, duration_s);
  const ImuLog imu = sim.true_calibration.Apply(sim.imu);
  std::printf(
      "Timing: simulated alignment scenario, %d repeats, %d IMU samples at %.0f Hz, %d mocap "
      "frames at %.0f Hz (%d markers), %d runs each\n",
      a.repeats, imu.size(), kTimingImuRateHz, sim.mocap.size(), sp.mocap.rate_hz,
      sim.mocap.num_markers(), kTimingRuns);
  // Wall times depend on what else runs: say how loaded the machine was.
  std::ifstream loadavg("/proc/loadavg");
  std::string load1;
  if (loadavg >> load1) std::printf("  load average (1 min) at the start: %s\n", load1.c_str());
  struct Case {
    const char* label;
    mimu::calib::OrientationSource from;
    bool drift;
  };
  const Case cases[] = {
      {"default (quaternions, offset only)", mimu::calib::OrientationSource::kAuto, false},
      {"quaternions, drift", mimu::calib::OrientationSource::kQuaternions, true},
      {"markers, drift", mimu::calib::OrientationSource::kMarkers, true},
  };
  for (const Case& c : cases) {
    AlignmentParams p;
    p.orientation_from = c.from;
    p.body.estimate_drift = c.drift;
    std::vector<double> total, cpu;
    std::string error;
    for (int i = 0; i < kTimingRuns; ++i) {
      const Run r = Align(imu, sim.mocap, p);
      if (!r.ok) {
        error = r.error;
        break;
      }
      total.push_back(r.ms);
      cpu.push_back(r.cpu_ms);
      if (i == 0) {
        std::printf("  %-36s first run: τ error %+.3f ms, frames %d, Ceres iterations %d\n",
                    c.label, 1e3 * (r.r.alignment.time_offset_s - sim.true_alignment.time_offset_s),
                    r.r.body.frames, r.r.body.solver_iterations);
      }
    }
    if (!error.empty()) {
      std::printf("  %-36s refused: %s\n", c.label, error.c_str());
      continue;
    }
    const double med = MedianOf(total);
    std::printf(
        "  %-36s AlignMocap wall median %.0f ms (min %.0f, max %.0f; CPU %.0f ms) -> %s the %.0f "
        "s target\n",
        c.label, med, *std::min_element(total.begin(), total.end()),
        *std::max_element(total.begin(), total.end()), MedianOf(cpu),
        med < 1e3 * kTimingTargetS ? "under" : "OVER", kTimingTargetS);
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app(
      "Issue 14's BROAD alignment figures: the dataset's own alignment, and the recovery of a "
      "known body rotation and delay");
  std::string dir = mimu::eval::DefaultBroadDir();
  std::string filter, write_dir;
  bool timing = false, sanity = false;
  app.add_option("--broad-dir", dir, "BROAD .mat directory (default: eval::DefaultBroadDir())");
  app.add_option("--trial", filter, "only trials whose file name contains this");
  app.add_option("--write-dir", write_dir,
                 "write <trial>/IMU.csv, MOCAP.csv (the modified mocap) and modification.json");
  app.add_flag("--timing", timing, "time AlignMocap on 100 000 simulated samples instead");
  app.add_flag("--sanity", sanity,
               "also check the composition on the simulator and a zero modification per trial");
  CLI11_PARSE(app, argc, argv);
  try {
    if (timing) {
      RunTiming();
      return 0;
    }
    if (!std::filesystem::is_directory(dir)) {
      std::printf("skipped: no BROAD directory %s\n", dir.c_str());
      return 0;
    }
    const int rc = RunBroadTrials(dir, filter, write_dir, sanity);
    if (sanity) RunSimSanity();
    return rc;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
}
