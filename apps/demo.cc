// `mimu demo`: the toolkit's main job on the embedded default, end to end and in seconds:
//   1. simulate a standardized test (default E30: rotation in a disturbed field between clean
//      periods, Fan et al. 2018 Section 3.5) with exact truth;
//   2. calibrate: simulate the calibration routine of the same sensor (same seed: the sensor's
//      errors depend on the seed only) and calibrate from that log as `mimu calibrate` does
//      (calib/calibrate.h), then apply it to the test's raw log;
//   3. smooth (Ceres batch smoother) and run every online filter;
//   4. score all against the simulated truth and print a table;
//   5. if the committed real-data excerpt data/broad_excerpt exists, smooth and filter it and
//      score against its optical reference (BROAD metrics, movement phase).
// Outputs go to --out-dir: the simulated logs, the calibration, every trajectory (CSV) and
// summary.json.
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "apps/commands.h"
#include "calib/calibrate.h"
#include "core/error.h"
#include "core/io/csv.h"
#include "core/io/json_io.h"
#include "core/signal.h"
#include "eval/calibration_json.h"
#include "eval/data_paths.h"
#include "eval/estimators.h"
#include "eval/metrics.h"
#include "eval/paper_tests.h"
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

/// Part 1–4: the simulated test.
nlohmann::json RunSimulated(sim::Scenario test, uint64_t seed, const std::string& out_dir) {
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
            << eval::FormatNumber(gyro_bias_error, 4) << " deg/s)\n"
            << "3. smoother and every filter on the calibrated log"
            << (sim::IsTestE(test) ? " (filters with the test's 0.05 a.u. rejection)" : "") << "\n";

  eval::TextTable t(
      {"method", "roll", "pitch", "yaw", "total", "heading", "incl.", "rating", "runtime [s]"});
  nlohmann::json methods = nlohmann::json::array();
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
    const eval::RmseSet& a = r.accuracy.all;
    t.AddRow({method, eval::FormatNumber(a.roll_deg, kDeg), eval::FormatNumber(a.pitch_deg, kDeg),
              eval::FormatNumber(a.yaw_deg, kDeg), eval::FormatNumber(a.total_deg, kDeg),
              eval::FormatNumber(a.heading_deg, kDeg), eval::FormatNumber(a.inclination_deg, kDeg),
              eval::RatingName(r.rating), eval::FormatNumber(runtime, kSeconds)});
    nlohmann::json j = r.ToJson();
    j["params"] = params;
    j["trajectory"] = traj_path;
    methods.push_back(std::move(j));
  }
  std::cout << "4. scores against the simulated truth: RMSE over all samples (deg); rating per "
               "Fan et al. 2018 Table 5 on the largest of roll/pitch/yaw"
            << (eval::HeadlineOf(test) != eval::Headline::kMaxRmse
                    ? " (here: " + eval::HeadlineDescription(eval::HeadlineOf(test)) + ")"
                    : "")
            << "\n\n"
            << t.Format() << "\n";
  return {
      {"scenario", name},
      {"seed", seed},
      {"samples", sim.imu.size()},
      {"calibration", "mimu calibrate on the simulated calibration routine (" + calib_path + ")"},
      {"calibration_hard_iron_error", hard_iron_error},
      {"calibration_gyro_bias_error_dps", gyro_bias_error},
      {"outputs", dir},
      {"methods", methods}};
}

/// Part 5: the real excerpt, when present.
nlohmann::json RunExcerpt(const std::string& out_dir) {
  const std::filesystem::path src = std::filesystem::path(eval::DefaultDataDir()) / "broad_excerpt";
  const std::string imu_path = (src / "imu.csv").string();
  const std::string ref_path = (src / "reference.csv").string();
  if (!std::filesystem::exists(imu_path) || !std::filesystem::exists(ref_path)) {
    std::cout << "5. real data: " << src.string()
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
  std::cout << "5. real data: " << src.string() << " (" << log.size() << " samples, "
            << static_cast<int>(mask.sum())
            << " in the movement phase; 25 s of BROAD trial 07, Laidig et al., Data 6(7):72, "
               "2021, CC BY 4.0), scored against its optical reference over movement == 1 "
               "(deg)\n\n";
  eval::TextTable t({"method", "total", "heading", "incl.", "roll", "pitch", "yaw", "runtime [s]"});
  nlohmann::json methods = nlohmann::json::array();
  for (const std::string& method : eval::EstimatorMethods()) {
    const eval::LogEstimator est = eval::MakeEstimator(method, {});
    const auto start = std::chrono::steady_clock::now();
    const Trajectory traj = est(log);
    const double runtime = SecondsSince(start);
    const std::string traj_path = dir + "/" + method + ".csv";
    io::WriteTrajectoryCsv(traj_path, traj);
    const eval::OrientationMetrics m = eval::ScoreOrientation(traj, ref, mask, log.gyr);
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
  return {{"input", imu_path}, {"reference", ref_path}, {"outputs", dir}, {"methods", methods}};
}

void Run(const DemoOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  const uint64_t seed = ParseSeed(o.seed);
  const sim::Scenario test = sim::ParsePaperTest(o.scenario);  // throws on an unknown name
  // Absolute, so the paths in summary.json hold from anywhere.
  const std::string out_dir = MakeDir(std::filesystem::absolute(o.out_dir).lexically_normal());
  std::cout << "mimu demo: simulate -> calibrate -> smooth + filters -> score (outputs in "
            << out_dir << ")\n\n";
  nlohmann::json summary;
  summary["simulated"] = RunSimulated(test, seed, out_dir);
  summary["broad_excerpt"] = RunExcerpt(out_dir);
  summary["total_time_s"] = SecondsSince(start);
  const std::string summary_path = (std::filesystem::path(out_dir) / "summary.json").string();
  io::WriteJsonFile(summary_path, summary);
  std::cout << "wrote " << summary_path << " (" << eval::FormatNumber(SecondsSince(start), 1)
            << " s in all)\n";
}

void Register(CLI::App& app) {
  auto opt = std::make_shared<DemoOptions>();
  CLI::App* cmd = app.add_subcommand(
      "demo", "Main job on the embedded default: simulate, calibrate, smooth, filter, score");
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
