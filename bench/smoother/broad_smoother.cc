// The smoother on every BROAD trial of a directory, beside offline VQF: total / heading /
// inclination RMSE (deg; movement phase, estimates as given, no time shift; eval/metrics) per
// trial and mean, the difference to VQF, and the smoothing time per trial (median of --runs
// runs, default 3). Prints issue 5's acceptance figures: mean total <= 1.3 deg, mean
// inclination <= 0.45 deg, no trial worse than VQF's total + 0.3 deg.
//
//   broad_smoother [--trials SUBSTRING] [--params SMOOTHER.json] [--runs N] [--hard-iron]
//                  [--diagnostics] [--add-hard-iron BX,BY,BZ] [--json OUT]
//
// --add-hard-iron adds a constant offset (µT, sensor frame) to every trial's magnetometer
// before smoothing (the scores stay against the unchanged reference; the VQF columns are of the
// unchanged data): a robustness test of the self-calibration against a calibrated sensor that
// gains a hard iron, e.g. −1.43,0.67,−1.79, the phone of 27_disturbed_phone_vibration_B
// (its rest field in the optical frame minus the undisturbed trials', in the sensor frame).
//
// --diagnostics adds three tables that are not scores:
//  - timing: the RMSE with the estimate read 1 sample early (q_{k-1} against reference k) and
//    1 sample late (q_{k+1}); it shows how much of the remaining error is a sub-sample timing
//    offset between the IMU and the optical reference, which the toolkit's time convention
//    (q_k after gyro sample k, as BROAD and VQF) keeps;
//  - IMU lag: the lag of the IMU behind the reference over the movement phase, from the gyro
//    against the reference's angular velocity (calib/time_offset.h); the "lag floor", the RMSE
//    of the reference against itself delayed by that lag (what a perfect estimator on the IMU's
//    time base would score from the lag alone); and the smoother's RMSE with its estimate read
//    that lag later (slerp); and that estimate once more with the constant earth-frame and
//    sensor-frame rotations that best explain its error removed (least squares over the
//    movement phase): a residual misalignment of the reference (optical world against gravity,
//    marker cluster against the IMU's axes) is invisible to any estimator that sees only the
//    IMU, so what remains after both is the part an estimator could still reduce;
//  - initial rest: the mean earth-frame error rotation (east, north, up components of
//    2·vec(q_est ⊗ q_ref*)) over the reference samples before the movement phase, and the
//    heading error that the north tilt component alone would cause through the magnetometer
//    (−tan(dip) · north): a heading offset at rest that the tilt does not explain is a
//    difference between the magnetometer's north and the reference's.
// --hard-iron additionally smooths 33_disturbed_attached_magnet_2cm (issue 5's hard-iron trial)
// and 27_disturbed_phone_vibration_B (a phone on the sensor: a hard iron) with the joint hard-iron
// estimate off and on (magnetometer.hard_iron.policy off / estimate), and, as a check of the
// premise rather than a method, with the hard iron fitted against the reference orientation over
// the samples the smoother kept, applied as a calibration (estimate off).
// --json OUT writes every figure, per trial, with the diagnostics under "diagnostics" when
// --diagnostics is given.
//
// The directory is eval::DefaultBroadDir() ($MIMU_BROAD_DIR, else ../shared/broad beside the
// checkout). The diagnostics are eval/broad_diagnostics.h, the VQF figures
// eval/broad_reference.h; this program runs the smoother, prints and writes JSON.
// BROAD: Laidig, Caruso, Cereatti, Seel, Data 6(7):72, 2021, CC BY 4.0.
#include <CLI/CLI.hpp>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/io/broad_mat.h"
#include "core/io/json_io.h"
#include "core/params_json.h"
#include "core/signal.h"
#include "eval/broad_diagnostics.h"
#include "eval/broad_reference.h"
#include "eval/broad_runner.h"
#include "eval/data_paths.h"
#include "eval/metrics.h"
#include "eval/tables.h"
#include "smoother/smoother.h"

namespace {

using mimu::eval::FormatNumber;

// Issue 5's targets on these 14 trials.
constexpr double kTargetMeanTotalDeg = 1.3;
constexpr double kTargetMeanInclinationDeg = 0.45;
constexpr double kTargetMarginOverVqfDeg = 0.3;

/// --hard-iron: issue 5's trial, and the phone trial, whose sensor-frame offset is a hard iron.
const std::vector<std::string> kHardIronTrials = {"33_disturbed_attached_magnet_2cm",
                                                  "27_disturbed_phone_vibration_B"};
constexpr int kDeg = 2;

struct Options {
  std::string trials, params, json;
  int runs = 3;
  bool hard_iron = false, diagnostics = false;
  std::vector<double> add_hard_iron;  ///< --add-hard-iron: µT, sensor frame (empty, or 3 values
                                      ///< as CLI11 enforces)
};

/// The trial with `offset` added to every magnetometer reading (--add-hard-iron).
mimu::io::BroadTrial WithAddedHardIron(const mimu::io::BroadTrial& trial,
                                       const mimu::Vec3& offset) {
  mimu::io::BroadTrial t = trial;
  t.imu.mag.rowwise() += offset.transpose();
  return t;
}

/// One trial smoothed `runs` times: the first run's result, the median wall time.
struct TrialRun {
  std::string name;
  int samples = 0;
  mimu::Trajectory trajectory;
  mimu::eval::OrientationMetrics metrics;  ///< set by the caller
  mimu::smoother::SmootherSummary summary;
  double median_runtime_s = 0.0;
  mimu::VecX mag_disturbed;                  ///< the trajectory's flag
  mimu::eval::BroadDiagnostics diagnostics;  ///< --diagnostics only
};

TrialRun SmoothTrial(const mimu::io::BroadTrial& trial,
                     const mimu::smoother::SmootherParams& params, int runs) {
  TrialRun r;
  r.name = trial.name;
  r.samples = trial.imu.size();
  std::vector<double> times;
  for (int i = 0; i < runs; ++i) {
    const auto start = std::chrono::steady_clock::now();
    mimu::smoother::SmootherResult res = mimu::smoother::Smooth(trial.imu, params);
    times.push_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    if (i == 0) {
      r.summary = res.summary;
      r.mag_disturbed = *res.trajectory.extra.Find("mag_disturbed");
      r.trajectory = std::move(res.trajectory);
    }
  }
  r.median_runtime_s = mimu::Median(times);
  return r;
}

/// Smooths and scores one trial outside the BROAD loop (the --hard-iron runs).
TrialRun SmoothAndScore(const mimu::io::BroadTrial& trial,
                        const mimu::smoother::SmootherParams& params, int runs) {
  TrialRun r = SmoothTrial(trial, params, runs);
  r.metrics = mimu::eval::ScoreBroadTrial(trial, r.trajectory);
  return r;
}

std::string Signed(double v) { return (v > 0 ? "+" : "") + FormatNumber(v, kDeg); }

std::vector<std::string> VqfCells(const mimu::eval::RmseSet& s, const mimu::eval::VqfFigures& v) {
  return {FormatNumber(v.total, kDeg),       FormatNumber(v.heading, kDeg),
          FormatNumber(v.inclination, kDeg), Signed(s.total_deg - v.total),
          Signed(s.heading_deg - v.heading), Signed(s.inclination_deg - v.inclination)};
}

nlohmann::json VqfJson(const mimu::eval::VqfFigures& v) {
  return {{"total_deg", v.total}, {"heading_deg", v.heading}, {"inclination_deg", v.inclination}};
}

/// The score table: per trial and mean, beside offline VQF; appends the trials worse than
/// VQF's total + margin to *worse and their JSON to *jtrials.
std::string ScoreTable(const std::vector<TrialRun>& runs,
                       const mimu::eval::OrientationMetrics& mean, bool diagnostics,
                       std::vector<std::string>* worse, nlohmann::json* jtrials) {
  const auto& vqf = mimu::eval::OfflineVqfFigures();
  mimu::eval::TextTable t({"trial", "total", "heading", "incl.", "VQF total", "heading", "incl.",
                           "d total", "d heading", "d incl.", "samples", "runtime [s]"});
  std::vector<std::string> names;
  double total_runtime = 0.0;
  int vqf_count = 0;
  for (const TrialRun& r : runs) {
    names.push_back(r.name);
    total_runtime += r.median_runtime_s;
    const mimu::eval::RmseSet& s = r.metrics.all;
    std::vector<std::string> row = {r.name, FormatNumber(s.total_deg, kDeg),
                                    FormatNumber(s.heading_deg, kDeg),
                                    FormatNumber(s.inclination_deg, kDeg)};
    nlohmann::json j = r.metrics.ToJson();
    j["trial"] = r.name;
    j["samples"] = r.samples;
    j["median_runtime_s"] = r.median_runtime_s;
    j["summary"] = mimu::io::WriteParams(r.summary);
    if (diagnostics) j["diagnostics"] = r.diagnostics.ToJson();
    auto it = vqf.find(r.name);
    if (it != vqf.end()) {
      const std::vector<std::string> cells = VqfCells(s, it->second);
      row.insert(row.end(), cells.begin(), cells.end());
      ++vqf_count;
      if (s.total_deg > it->second.total + kTargetMarginOverVqfDeg) worse->push_back(r.name);
      j["vqf_offline"] = VqfJson(it->second);
    } else {
      row.insert(row.end(), {"-", "-", "-", "-", "-", "-"});
    }
    row.push_back(std::to_string(r.samples));
    row.push_back(FormatNumber(r.median_runtime_s, 3));
    t.AddRow(row);
    jtrials->push_back(std::move(j));
  }
  t.AddSeparator();
  std::vector<std::string> mrow = {"mean", FormatNumber(mean.all.total_deg, kDeg),
                                   FormatNumber(mean.all.heading_deg, kDeg),
                                   FormatNumber(mean.all.inclination_deg, kDeg)};
  if (vqf_count > 0) {
    const std::vector<std::string> cells =
        VqfCells(mean.all, mimu::eval::OfflineVqfMeanOver(names));
    mrow.insert(mrow.end(), cells.begin(), cells.end());
  } else {
    mrow.insert(mrow.end(), {"-", "-", "-", "-", "-", "-"});
  }
  mrow.push_back("");
  mrow.push_back(FormatNumber(total_runtime / runs.size(), 3));
  t.AddRow(mrow);
  std::string out = t.Format() + "\n";
  if (vqf_count < static_cast<int>(runs.size())) {
    out +=
        "(VQF mean over the " + std::to_string(vqf_count) + " trial(s) with a published figure)\n";
  }
  return out;
}

void PrintVerdicts(const mimu::eval::OrientationMetrics& mean, size_t trials,
                   const std::vector<std::string>& worse) {
  auto verdict = [](bool ok) { return ok ? "yes" : "NO"; };
  std::cout << "Issue 5 targets (set for the 14 trials of ../shared/broad; run here on " << trials
            << "):\n"
            << "  mean total <= " << kTargetMeanTotalDeg
            << " deg: " << FormatNumber(mean.all.total_deg, kDeg) << " -> "
            << verdict(mean.all.total_deg <= kTargetMeanTotalDeg) << "\n"
            << "  mean inclination <= " << kTargetMeanInclinationDeg
            << " deg: " << FormatNumber(mean.all.inclination_deg, kDeg) << " -> "
            << verdict(mean.all.inclination_deg <= kTargetMeanInclinationDeg) << "\n"
            << "  no trial worse than VQF total + " << kTargetMarginOverVqfDeg << " deg: ";
  if (worse.empty()) {
    std::cout << "yes\n";
  } else {
    std::cout << "NO (";
    for (size_t i = 0; i < worse.size(); ++i) std::cout << (i ? ", " : "") << worse[i];
    std::cout << ")\n";
  }
}

/// --hard-iron on one trial: the joint estimate off and on, and the reference-orientation fit
/// applied as a calibration. Returns its JSON.
nlohmann::json HardIronTrial(const std::string& path, const std::string& hard_iron_trial,
                             const mimu::smoother::SmootherParams& params, int runs,
                             const mimu::Vec3& added) {
  nlohmann::json jhard;
  const mimu::io::BroadTrial trial = WithAddedHardIron(mimu::io::ReadBroadMat(path), added);
  mimu::eval::TextTable h(
      {"hard iron", "total", "heading", "incl.", "hard iron [uT]", "runtime [s]"});
  auto add_row = [&](const std::string& label, const std::string& key, const TrialRun& r,
                     const mimu::Vec3* b) {
    h.AddRow({label, FormatNumber(r.metrics.all.total_deg, kDeg),
              FormatNumber(r.metrics.all.heading_deg, kDeg),
              FormatNumber(r.metrics.all.inclination_deg, kDeg),
              b != nullptr ? "[" + FormatNumber(b->x(), 2) + ", " + FormatNumber(b->y(), 2) + ", " +
                                 FormatNumber(b->z(), 2) + "]"
                           : "-",
              FormatNumber(r.median_runtime_s, 3)});
    nlohmann::json j = r.metrics.ToJson();
    j["summary"] = mimu::io::WriteParams(r.summary);
    if (b != nullptr) j["hard_iron"] = {b->x(), b->y(), b->z()};
    jhard[key] = j;
  };
  mimu::smoother::SmootherParams p = params;
  p.magnetometer.hard_iron.policy = mimu::smoother::HardIronPolicy::kOff;
  const TrialRun off = SmoothAndScore(trial, p, runs);
  add_row("joint estimate off", "off", off, nullptr);
  p.magnetometer.hard_iron.policy = mimu::smoother::HardIronPolicy::kEstimate;
  const TrialRun on = SmoothAndScore(trial, p, runs);
  add_row("joint estimate on", "on", on, &on.summary.hard_iron);
  // Not a method, a check of the premise: the hard iron fitted against the REFERENCE
  // orientation (eval::FitHardIronToReference) over the samples the smoother without it kept,
  // the magnetometer read at the smoother's latency estimate, then subtracted from the log as
  // a calibration and smoothed with the joint estimate off. If even this offset
  // scores worse than none, no hard-iron estimate from the log can win on this trial. (The
  // corrected log's run estimates its own latency, as any run of the smoother does.)
  const mimu::calib::OrientedHardIronFit fit =
      mimu::eval::FitHardIronToReference(trial, off.summary.mag_delay_s, off.mag_disturbed);
  jhard["reference_fit_details"] = {
      {"ok", fit.ok},
      {"samples", fit.used},
      {"rms_residual", fit.rms_residual},
      {"conditioning", fit.conditioning},
      {"hard_iron", {fit.hard_iron.x(), fit.hard_iron.y(), fit.hard_iron.z()}},
      {"hard_iron_std", {fit.hard_iron_std.x(), fit.hard_iron_std.y(), fit.hard_iron_std.z()}}};
  if (fit.ok) {
    mimu::io::BroadTrial corrected = trial;
    corrected.imu.mag.rowwise() -= fit.hard_iron.transpose();
    p.magnetometer.hard_iron.policy = mimu::smoother::HardIronPolicy::kOff;
    const TrialRun oracle = SmoothAndScore(corrected, p, runs);
    add_row("reference fit, as calibration", "reference_fit", oracle, &fit.hard_iron);
  }
  std::cout << "\n"
            << hard_iron_trial << ", smoother params as above (reference fit: " << fit.used
            << " samples the smoother kept, rms residual " << FormatNumber(fit.rms_residual, 2)
            << " uT" << (fit.ok ? "" : "; no fit: orientations too alike") << "):\n"
            << h.Format();
  if (hard_iron_trial == kHardIronTrials[0]) {
    std::cout << "Issue 5 target: with the joint hard iron, " << hard_iron_trial
              << " beats itself without it: " << FormatNumber(on.metrics.all.total_deg, kDeg)
              << " vs " << FormatNumber(off.metrics.all.total_deg, kDeg) << " deg total -> "
              << (on.metrics.all.total_deg < off.metrics.all.total_deg ? "yes" : "NO") << "\n";
  }
  return jhard;
}

int Run(const Options& o) {
  if (o.runs < 1) throw mimu::Error("--runs must be >= 1");
  const mimu::smoother::SmootherParams params =
      o.params.empty() ? mimu::smoother::SmootherParams()
                       : mimu::io::ParamsFromJson<mimu::smoother::SmootherParams>(
                             mimu::io::ReadJsonFile(o.params), o.params + ": smoother params");
  const std::string dir = mimu::eval::DefaultBroadDir();
  const mimu::Vec3 added =
      o.add_hard_iron.empty()
          ? mimu::Vec3::Zero()
          : mimu::Vec3(o.add_hard_iron[0], o.add_hard_iron[1], o.add_hard_iron[2]);

  std::cout << "Smoother on BROAD (" << dir << "): RMSE in deg over movement == 1, as given; "
            << "runtime = median of " << o.runs << " run(s), wall clock, num_threads "
            << params.solver.num_threads << "\n"
            << "Offline VQF: ../shared/broad/README.md 'Reference figures on these files' "
               "(Laidig & Seel 2023 C++ implementation, default parameters, 9-axis)\n"
            << "BROAD: Laidig, Caruso, Cereatti, Seel, Data 6(7):72, 2021, CC BY 4.0\n";
  if (!added.isZero()) {
    std::cout << "--add-hard-iron: [" << FormatNumber(added.x(), 2) << ", "
              << FormatNumber(added.y(), 2) << ", " << FormatNumber(added.z(), 2)
              << "] uT added to every magnetometer reading (sensor frame); the VQF columns "
                 "are of the unchanged data\n";
  }
  std::cout << "\n";
  std::vector<TrialRun> runs;
  mimu::eval::BroadRunOptions options;
  options.path_contains = o.trials;
  const mimu::eval::BroadRunResult broad = mimu::eval::RunBroad(
      dir, "smoother",
      [&](const mimu::io::BroadTrial& given) {
        const mimu::io::BroadTrial trial = WithAddedHardIron(given, added);
        runs.push_back(SmoothTrial(trial, params, o.runs));
        if (o.diagnostics) {
          runs.back().diagnostics = mimu::eval::DiagnoseBroadTrial(trial, runs.back().trajectory);
        }
        return runs.back().trajectory;
      },
      options);
  std::vector<mimu::eval::BroadDiagnosticsRow> diag_rows;
  for (size_t i = 0; i < runs.size(); ++i) {
    runs[i].metrics = broad.trials[i].metrics;
    runs[i].trajectory = mimu::Trajectory();  // no longer needed
    diag_rows.push_back(
        {runs[i].name, runs[i].metrics.all, runs[i].summary.dip_deg, runs[i].diagnostics});
  }
  std::vector<std::string> worse_than_vqf;
  nlohmann::json jtrials = nlohmann::json::array();
  std::cout << ScoreTable(runs, broad.mean, o.diagnostics, &worse_than_vqf, &jtrials);
  PrintVerdicts(broad.mean, runs.size(), worse_than_vqf);
  if (o.diagnostics) std::cout << mimu::eval::FormatBroadDiagnostics(diag_rows);

  nlohmann::json jhard_all;
  for (const std::string& hard_iron_trial :
       o.hard_iron ? kHardIronTrials : std::vector<std::string>{}) {
    const std::string path = dir + "/" + hard_iron_trial + ".mat";
    if (!std::filesystem::exists(path)) {
      std::cout << "\n--hard-iron: " << path << " not found, skipped\n";
      jhard_all[hard_iron_trial] = {{"skipped", "not found: " + path}};
      continue;
    }
    jhard_all[hard_iron_trial] = HardIronTrial(path, hard_iron_trial, params, o.runs, added);
  }

  if (!o.json.empty()) {
    std::vector<std::string> names;
    for (const TrialRun& r : runs) names.push_back(r.name);
    nlohmann::json j = {{"dir", dir},
                        {"params", mimu::io::WriteParams(params)},
                        {"added_hard_iron_uT", {added.x(), added.y(), added.z()}},
                        {"trials", jtrials},
                        {"mean", broad.mean.ToJson()},
                        {"vqf_offline_mean", VqfJson(mimu::eval::OfflineVqfMeanOver(names))}};
    if (o.hard_iron) j["hard_iron"] = jhard_all;
    mimu::io::WriteJsonFile(o.json, j);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The smoother on every BROAD trial beside offline VQF (issue 5's figures)"};
  Options o;
  app.add_option("--trials", o.trials, "only trials whose file name contains this");
  app.add_option("--params", o.params, "smoother params JSON")->check(CLI::ExistingFile);
  app.add_option("--runs", o.runs, "runs per trial; the runtime is their median")
      ->capture_default_str();
  app.add_flag("--hard-iron", o.hard_iron,
               "also smooth the hard-iron trials with the joint estimate off and on");
  app.add_flag("--diagnostics", o.diagnostics, "add the timing, IMU lag and initial-rest tables");
  app.add_option("--add-hard-iron", o.add_hard_iron,
                 "add this offset (uT, sensor frame: BX,BY,BZ) to every trial's magnetometer "
                 "before smoothing")
      ->delimiter(',')
      ->expected(3);
  app.add_option("--json", o.json, "write every figure to this JSON file");
  CLI11_PARSE(app, argc, argv);
  try {
    return Run(o);
  } catch (const std::exception& e) {
    std::cerr << "broad_smoother: error: " << e.what() << "\n";
    return 1;
  }
}
