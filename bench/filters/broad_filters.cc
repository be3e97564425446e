// Scores every 9-axis filter (gda, iecf, dlkf, ekf, mahony; optionally iecf6) on every BROAD
// trial in a directory and prints total / heading / inclination RMSE (deg; movement phase, as
// given, no time shift; eval/metrics) per trial and the mean: the figures of issue 4's closing
// note. BROAD: Laidig et al., Data 6(7):72, 2021, CC BY 4.0.
//
//   broad_filters [--methods gda,iecf,...] [--params JSON] [--trials SUBSTRING] [--json OUT]
//
// The directory is eval::DefaultBroadDir() ($MIMU_BROAD_DIR, else ../shared/broad). --params is
// a JSON object applied to every method (e.g. '{"preset":"paper"}'), or an object keyed by
// method name ('{"iecf": {...}, "ekf": {...}}').
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/io/broad_mat.h"
#include "eval/broad_runner.h"
#include "eval/data_paths.h"
#include "eval/filter_config.h"
#include "eval/metrics.h"
#include "eval/tables.h"
#include "filters/filter.h"

namespace {

struct Options {
  std::vector<std::string> methods =
      mimu::filters::FilterMethodNames(mimu::filters::NineAxisFilterMethods());
  std::string params = "{}";
  std::string trial_filter;
  std::string json_out;
};

/// The params of `method`: all[method] when `all` is keyed by method name (then a method
/// without a key gets {}), else `all` itself.
nlohmann::json ParamsFor(const nlohmann::json& all, const std::string& method) {
  if (all.is_object() && all.contains(method) && all[method].is_object()) return all[method];
  bool keyed = false;
  for (const auto& m : mimu::filters::FilterMethodNames(mimu::filters::FilterMethods())) {
    keyed = keyed || all.contains(m);
  }
  return keyed ? nlohmann::json::object() : all;
}

int Run(const Options& opt) {
  const nlohmann::json params = nlohmann::json::parse(opt.params);
  const std::string dir = mimu::eval::DefaultBroadDir();

  std::vector<mimu::io::BroadTrial> trials;
  for (const std::string& path : mimu::eval::ListBroadTrials(dir)) {
    if (!opt.trial_filter.empty() && path.find(opt.trial_filter) == std::string::npos) continue;
    trials.push_back(mimu::io::ReadBroadMat(path));
  }
  std::vector<mimu::eval::BroadRunResult> runs;
  for (const std::string& method : opt.methods) {
    mimu::eval::BroadRunResult run;
    run.method = method;
    const mimu::filters::FilterConfig config =
        mimu::eval::FilterConfigFromJson(method, ParamsFor(params, method));
    std::vector<mimu::eval::OrientationMetrics> all;
    for (const auto& trial : trials) {
      const auto t0 = std::chrono::steady_clock::now();
      const mimu::Trajectory est = mimu::filters::RunFilter(config, trial.imu);
      const auto t1 = std::chrono::steady_clock::now();
      mimu::eval::BroadTrialResult r;
      r.name = trial.name;
      r.metrics = mimu::eval::ScoreBroadTrial(trial, est);
      r.runtime_s = std::chrono::duration<double>(t1 - t0).count();
      run.total_runtime_s += r.runtime_s;
      all.push_back(r.metrics);
      run.trials.push_back(r);
    }
    run.mean = mimu::eval::MeanOfTrials(all);
    run.mean_runtime_s = run.total_runtime_s / trials.size();
    runs.push_back(run);
  }
  std::cout << "BROAD (" << trials.size() << " trials in " << dir
            << "), RMSE in deg over movement == 1, params " << params.dump() << "\n";
  std::cout << mimu::eval::FormatBroadComparison(runs);
  if (!opt.json_out.empty()) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& run : runs) j.push_back(mimu::eval::ToJson(run));
    std::ofstream(opt.json_out) << j.dump(2) << "\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  CLI::App app{"Scores the 9-axis filters on every BROAD trial (RMSE in deg over movement)"};
  app.add_option("--methods", opt.methods, "comma-separated filter methods")->delimiter(',');
  app.add_option("--params", opt.params,
                 "params JSON for every method, or an object keyed by method name");
  app.add_option("--trials", opt.trial_filter, "only the trials whose path contains this");
  app.add_option("--json", opt.json_out, "also write every figure to this JSON file");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help prints and succeeds; a usage error is one line and exit code 2.
    if (e.get_exit_code() == 0) return app.exit(e);
    std::cerr << "broad_filters: error: " << e.what() << " (see --help)\n";
    return 2;
  }
  try {
    return Run(opt);
  } catch (const std::exception& e) {
    std::cerr << "broad_filters: error: " << e.what() << "\n";
    return 1;
  }
}
