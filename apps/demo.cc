// `mimu demo`: the toolkit's main job on the embedded default, end to end and in seconds:
//   1. simulate a standardized test (default E30: rotation in a disturbed field between clean
//      periods, Fan et al. 2018 Section 3.5) with exact truth;
//   2. calibrate: simulate the calibration routine of the same sensor (same seed: the sensor's
//      errors depend on the seed only) and calibrate from that log as `mimu calibrate` does
//      (calib/calibrate.h), then apply it to the test's raw log;
//   3. align the test's simulated motion capture to the IMU as `mimu align` does
//      (calib/alignment.h: marker-to-IMU rotation, time offset, mocap world to earth);
//   4. smooth (Ceres batch smoother) and run every online filter;
//   5. score all against the simulated truth and against the aligned mocap, and print a table;
//   6. if the committed real-data excerpt data/broad_excerpt exists, smooth and filter it and
//      score against its optical reference (BROAD metrics, movement phase);
//   7. write report.html: the plots of both (eval/evaluation_report.h).
// Outputs go to --out-dir: the simulated logs, the calibration, the alignment, every trajectory
// (CSV), summary.json and report.html.
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "apps/commands.h"
#include "calib/alignment.h"
#include "calib/calibrate.h"
#include "core/error.h"
#include "core/io/csv.h"
#include "core/io/json_io.h"
#include "core/signal.h"
#include "eval/alignment_json.h"
#include "eval/alignment_scoring.h"
#include "eval/calibration_json.h"
#include "eval/data_paths.h"
#include "eval/estimators.h"
#include "eval/evaluation_report.h"
#include "eval/metrics.h"
#include "eval/paper_tests.h"
#include "eval/report.h"
#include "eval/tables.h"
#include "sim/scenarios.h"

namespace mimu::apps {
namespace {

constexpr int kDeg = 2;
constexpr int kSeconds = 3;
/// Timestamps that went through decimal text may differ in the last digits only.
constexpr double kSameTimestampTolerance_s = 1e-9;

struct DemoOptions {
  std::string out_dir = "mimu_demo_out";
  std::string scenario = "E30";
  std::string seed = "1";  // parsed here so a bad value is a one-line mimu::Error
};

uint64_t ParseSeed(const std::string& text) {
  size_t used = 0;
  unsigned long long v = 0;
  try {
    v = std::stoull(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || text[0] == '-') {
    throw Error("--seed must be a non-negative integer, got '" + text + "'");
  }
  return static_cast<uint64_t>(v);
}

std::string MakeDir(const std::filesystem::path& p) {
  io::CreateOutputDirectories(p.string());
  return p.string();
}

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

/// Part 1–5: the simulated test; its plots go to `report`.
nlohmann::json RunSimulated(sim::Scenario test, uint64_t seed, const std::string& out_dir,
                            std::vector<eval::report::Section>* report) {
  const std::string name = sim::ScenarioName(test);
  const std::string dir = MakeDir(std::filesystem::path(out_dir) / "sim");
  const sim::SimOutput sim = eval::SimulatePaperTest(name, seed);
  sim::WriteScenario(sim, dir);
  const std::string calib_path = dir + "/calibration.json";
  const std::string routine_dir = MakeDir(std::filesystem::path(out_dir) / "calibration_routine");
  const sim::SimOutput routine = sim::RunScenario(sim::Scenario::kCalibration, seed);
  sim::WriteScenario(routine, routine_dir);
  const calib::CalibrateParams calib_params;
  const calib::CalibrationResult cal = calib::CalibrateFromLog(routine.imu, {}, calib_params);
  io::WriteJsonFile(calib_path,
                    eval::CalibrationResultToJson(cal, calib_params, routine_dir + "/imu.csv"));
  const ImuLog calibrated = cal.calibration.Apply(sim.imu);
  const double hard_iron_error =
      (cal.calibration.mag_hard_iron - sim.true_calibration.mag_hard_iron).norm();
  const double gyro_bias_error =
      (cal.calibration.gyr_bias - sim.true_calibration.gyr_bias).norm() * kRadToDeg;
  std::cout << "1. simulated test " << name << " (seed " << seed << "): " << sim.imu.size()
            << " samples at " << sim.params.rate_hz << " Hz over "
            << sim.imu.t[sim.imu.size() - 1] - sim.imu.t[0] << " s, " << sim.events.size()
            << " magnetic disturbance episode(s) -> " << dir << "\n"
            << "2. calibrated with `mimu calibrate` from a simulated calibration routine of the "
               "same sensor ("
            << routine_dir << ", " << routine.imu.size() << " samples; magnetometer fit '"
            << (cal.mag ? calib::MagFitTypeName(cal.mag->type) : "none") << "') -> " << calib_path
            << "\n   (not the simulator's true calibration: hard iron off by "
            << eval::FormatNumber(hard_iron_error, 3) << " uT, gyro bias by "
            << eval::FormatNumber(gyro_bias_error, 4) << " deg/s)\n";
  // 3. The test's motion capture aligned to the calibrated IMU, as `mimu align` does. A test
  // without rotation (B, C, D are static) cannot determine it: the tool's refusal is shown.
  const calib::AlignmentParams align_params;
  calib::AlignmentResult al;
  nlohmann::json align_json;
  std::string align_refusal;
  try {
    al = calib::AlignMocap(calibrated, sim.mocap, align_params);
  } catch (const Error& err) {
    align_refusal = err.what();
  }
  if (align_refusal.empty()) {
    const std::string align_path = dir + "/alignment.json";
    const std::string mocap_ref_path = dir + "/mocap_reference.csv";
    io::WriteJsonFile(align_path, eval::AlignmentResultToJson(al, align_params, dir + "/imu.csv",
                                                              dir + "/mocap.csv"));
    io::WriteTrajectoryCsv(mocap_ref_path, al.reference);
    const eval::AlignmentErrors ae = eval::CompareAlignment(al, sim);
    std::cout << "3. aligned the simulated mocap to the IMU with `mimu align` -> " << align_path
              << "\n   (against the simulator's truth: " << eval::FormatAlignmentErrors(ae)
              << ")\n";
    align_json = {{"alignment", align_path},
                  {"mocap_reference", mocap_ref_path},
                  {"errors",
                   {{"body_deg", ae.body_deg},
                    {"time_offset_ms", ae.time_offset_ms},
                    {"world_tilt_deg", ae.world_tilt_deg},
                    {"world_heading_deg", ae.world_heading_deg},
                    {"reference_rms_deg", ae.reference_rms_deg}}}};
  } else {
    std::cout << "3. mocap alignment: not determined by this test (" << align_refusal << ")\n";
    align_json = {{"refused", align_refusal}};
  }
  std::cout << "4. smoother and every filter on the calibrated log"
            << (sim::IsTestE(test) ? " (filters with the test's 0.05 a.u. rejection)" : "") << "\n";

  eval::TextTable t({"method", "roll", "pitch", "yaw", "total", "heading", "incl.", "rating",
                     "total vs mocap", "runtime [s]"});
  nlohmann::json methods = nlohmann::json::array();
  eval::PaperEvaluation e;  // the same run as one test and seed, for the report
  e.tests = {name};
  e.methods = eval::EstimatorMethods();
  eval::PaperReportSeries series;
  Trajectory smoothed;
  const ImuLog& cal_log = calibrated;
  for (const std::string& method : eval::EstimatorMethods()) {
    const nlohmann::json params = eval::ProtocolParams(name, method, {});
    const eval::LogEstimator est = eval::MakeEstimator(method, params);
    const auto start = std::chrono::steady_clock::now();
    const Trajectory traj = est(calibrated);
    const double runtime = SecondsSince(start);
    const std::string traj_path = dir + "/" + method + ".csv";
    io::WriteTrajectoryCsv(traj_path, traj);
    eval::PaperTestResult r = eval::ScorePaperTest(sim, traj);
    r.method = method;
    r.runtime_s = runtime;
    // The smoother comes first (EstimatorMethods()); the filters are also scored against it.
    if (method == "smoother") {
      smoothed = traj;
    } else if (smoothed.size() == traj.size()) {
      r.scored_vs_smoother = true;
      r.accuracy_vs_smoother = eval::ScoreOrientation(traj, smoothed, VecX(), cal_log.gyr);
    }
    eval::OrientationMetrics vs_mocap;
    vs_mocap.all.total_deg = NAN;
    if (align_refusal.empty()) {
      vs_mocap = eval::ScoreOrientation(traj, al.reference, VecX(), cal_log.gyr);
    }
    const eval::RmseSet& a = r.accuracy.all;
    t.AddRow({method, eval::FormatNumber(a.roll_deg, kDeg), eval::FormatNumber(a.pitch_deg, kDeg),
              eval::FormatNumber(a.yaw_deg, kDeg), eval::FormatNumber(a.total_deg, kDeg),
              eval::FormatNumber(a.heading_deg, kDeg), eval::FormatNumber(a.inclination_deg, kDeg),
              eval::RatingName(r.rating), eval::FormatNumber(vs_mocap.all.total_deg, kDeg),
              eval::FormatNumber(runtime, kSeconds)});
    series.Add(sim, method, traj);
    e.results.push_back(r);
    e.summaries.push_back(eval::SummarizeSeeds({r}));
    nlohmann::json j = r.ToJson();
    if (align_refusal.empty()) j["vs_aligned_mocap"] = vs_mocap.ToJson();
    j["params"] = params;
    j["trajectory"] = traj_path;
    methods.push_back(std::move(j));
  }
  for (eval::report::Section& sec : series.Sections(e)) report->push_back(std::move(sec));
  std::cout << "5. scores against the simulated truth: RMSE over all samples (deg); rating per "
               "Fan et al. 2018 Table 5 on the largest of roll/pitch/yaw"
            << (eval::HeadlineOf(test) != eval::Headline::kMaxRmse
                    ? " (here: " + eval::HeadlineDescription(eval::HeadlineOf(test)) + ")"
                    : "")
            << "; 'total vs mocap': against the aligned mocap instead\n\n"
            << t.Format() << "\n";
  return {
      {"scenario", name},
      {"alignment", align_json},
      {"seed", seed},
      {"samples", sim.imu.size()},
      {"calibration", "mimu calibrate on the simulated calibration routine (" + calib_path + ")"},
      {"calibration_hard_iron_error", hard_iron_error},
      {"calibration_gyro_bias_error_dps", gyro_bias_error},
      {"outputs", dir},
      {"methods", methods}};
}

/// Part 6: the real excerpt, when present; its plots go to `report`.
nlohmann::json RunExcerpt(const std::string& out_dir, std::vector<eval::report::Section>* report) {
  const std::filesystem::path src = std::filesystem::path(eval::DefaultDataDir()) / "broad_excerpt";
  const std::string imu_path = (src / "imu.csv").string();
  const std::string ref_path = (src / "reference.csv").string();
  if (!std::filesystem::exists(imu_path) || !std::filesystem::exists(ref_path)) {
    std::cout << "6. real data: " << src.string()
              << " not found (set MIMU_DATA_DIR to the toolkit's data/ folder); skipped\n";
    return {{"skipped", src.string() + " not found"}};
  }
  const ImuLog log = io::ReadImuCsv(imu_path);
  const Trajectory ref_raw = io::ReadTrajectoryCsv(ref_path);
  const bool same_t = ref_raw.size() == log.size() &&
                      (ref_raw.t - log.t).cwiseAbs().maxCoeff() <= kSameTimestampTolerance_s;
  const Trajectory ref = same_t ? ref_raw : ResampleOrientation(ref_raw, log.t);
  const VecX mask = eval::MovementMask(ref, ref_path);
  const std::string dir = MakeDir(std::filesystem::path(out_dir) / "broad_excerpt");
  std::cout << "6. real data: " << src.string() << " (" << log.size() << " samples, "
            << static_cast<int>(mask.sum())
            << " in the movement phase; 25 s of BROAD trial 07, Laidig et al., Data 6(7):72, "
               "2021, CC BY 4.0), scored against its optical reference over movement == 1 "
               "(deg)\n\n";
  eval::TextTable t({"method", "total", "heading", "incl.", "roll", "pitch", "yaw", "runtime [s]"});
  nlohmann::json methods = nlohmann::json::array();
  io::BroadTrial trial;  // the excerpt as a one-trial BROAD run, for the report
  trial.name = "broad_excerpt";
  trial.imu = log;
  trial.reference = ref;
  eval::BroadResults results;
  results.dir = src.string();
  eval::BroadReportSeries series;
  for (const std::string& method : eval::EstimatorMethods()) {
    const eval::LogEstimator est = eval::MakeEstimator(method, {});
    const auto start = std::chrono::steady_clock::now();
    const Trajectory traj = est(log);
    const double runtime = SecondsSince(start);
    const std::string traj_path = dir + "/" + method + ".csv";
    io::WriteTrajectoryCsv(traj_path, traj);
    const eval::OrientationMetrics m = eval::ScoreOrientation(traj, ref, mask, log.gyr);
    series.Add(trial, method, traj);
    eval::BroadRunResult run;
    run.method = method;
    run.trials.push_back({trial.name, m, std::nullopt, runtime, log.size()});
    run.mean = m;
    results.runs.push_back(std::move(run));
    const eval::RmseSet& a = m.all;
    t.AddRow({method, eval::FormatNumber(a.total_deg, kDeg),
              eval::FormatNumber(a.heading_deg, kDeg), eval::FormatNumber(a.inclination_deg, kDeg),
              eval::FormatNumber(a.roll_deg, kDeg), eval::FormatNumber(a.pitch_deg, kDeg),
              eval::FormatNumber(a.yaw_deg, kDeg), eval::FormatNumber(runtime, kSeconds)});
    nlohmann::json j = m.ToJson();
    j["method"] = method;
    j["runtime_s"] = runtime;
    j["trajectory"] = traj_path;
    methods.push_back(std::move(j));
  }
  std::cout << t.Format() << "\n";
  std::vector<eval::report::Section> sections = series.Sections(results);
  for (eval::report::Section& sec : sections) {
    sec.heading = "Real data: " + sec.heading;
    report->push_back(std::move(sec));
  }
  return {{"input", imu_path}, {"reference", ref_path}, {"outputs", dir}, {"methods", methods}};
}

void Run(const DemoOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  const uint64_t seed = ParseSeed(o.seed);
  const sim::Scenario test = sim::ParsePaperTest(o.scenario);  // throws on an unknown name
  // Absolute, so the paths in summary.json hold from anywhere.
  const std::string out_dir = MakeDir(std::filesystem::absolute(o.out_dir).lexically_normal());
  std::cout << "mimu demo: simulate -> calibrate -> align -> smooth + filters -> score -> report "
               "(outputs in "
            << out_dir << ")\n\n";
  nlohmann::json summary;
  std::vector<eval::report::Section> report;
  summary["simulated"] = RunSimulated(test, seed, out_dir, &report);
  summary["broad_excerpt"] = RunExcerpt(out_dir, &report);
  const std::string page = (std::filesystem::path(out_dir) / "report.html").string();
  eval::report::WriteReport(page, "mimukit demo: test " + o.scenario + ", seed " + o.seed,
                            "simulate, calibrate, align, smooth, filter, score; real data: 25 s "
                            "of BROAD trial 07 (Laidig et al., Data 6(7):72, 2021, CC BY 4.0)",
                            report);
  summary["report"] = page;
  summary["total_time_s"] = SecondsSince(start);
  const std::string summary_path = (std::filesystem::path(out_dir) / "summary.json").string();
  io::WriteJsonFile(summary_path, summary);
  std::cout << "7. wrote " << summary_path << " (" << eval::FormatNumber(SecondsSince(start), 1)
            << " s in all)\n\nOpen the report: " << page << "\n";
}

void Register(CLI::App& app) {
  auto opt = std::make_shared<DemoOptions>();
  CLI::App* cmd = app.add_subcommand("demo",
                                     "Main job on the embedded default: simulate, calibrate, "
                                     "align, smooth, filter, score, report");
  cmd->add_option("--out-dir", opt->out_dir, "output directory (created if needed)")
      ->capture_default_str();
  cmd->add_option("--seed", opt->seed, "simulation seed")->capture_default_str();
  cmd->add_option("--scenario", opt->scenario, "simulated test: A, B, C, D, E10, E30, E60")
      ->capture_default_str();
  cmd->callback([opt] { Run(*opt); });
}

const CommandRegistrar kRegistrar("demo", &Register);

}  // namespace
}  // namespace mimu::apps
