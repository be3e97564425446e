// Scores every 9-axis filter (gda, iecf, dlkf, ekf, mahony; optionally iecf6) on every BROAD
// trial in a directory and prints total / heading / inclination RMSE (deg; movement phase, as
// given, no time shift; eval/metrics) per trial and the mean: the figures of issue 4's closing
// note. BROAD: Laidig et al., Data 6(7):72, 2021, CC BY 4.0.
//
//   broad_filters [--methods gda,iecf,...] [--params JSON] [--trials SUBSTRING] [--json OUT]
//
// The directory is $MIMU_BROAD_DIR, else the compile-time MIMU_DEFAULT_BROAD_DIR. --params is
// a JSON object applied to every method (e.g. '{"preset":"paper"}'), or an object keyed by
// method name ('{"iecf": {...}, "ekf": {...}}').
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/io/broad_mat.h"
#include "eval/broad_runner.h"
#include "eval/data_paths.h"
#include "eval/metrics.h"
#include "eval/tables.h"
#include "filters/filter.h"

namespace {

std::vector<std::string> Split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

nlohmann::json ParamsFor(const nlohmann::json& all, const std::string& method) {
  if (all.is_object() && all.contains(method) && all[method].is_object()) return all[method];
  bool keyed = false;
  for (const auto& m : mimu::filters::FilterMethods()) keyed = keyed || all.contains(m);
  return keyed ? nlohmann::json::object() : all;
}

int Run(int argc, char** argv) {
  std::vector<std::string> methods = mimu::filters::NineAxisFilterMethods();
  nlohmann::json params = nlohmann::json::object();
  std::string json_out;
  std::string trial_filter;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--methods" && i + 1 < argc) {
      methods = Split(argv[++i]);
    } else if (arg == "--params" && i + 1 < argc) {
      params = nlohmann::json::parse(argv[++i]);
    } else if (arg == "--trials" && i + 1 < argc) {
      trial_filter = argv[++i];
    } else if (arg == "--json" && i + 1 < argc) {
      json_out = argv[++i];
    } else {
      std::cerr << "usage: broad_filters [--methods a,b] [--params JSON] [--trials SUBSTRING] "
                   "[--json OUT]\n";
      return 2;
    }
  }
  const std::string dir = mimu::eval::DefaultBroadDir();

  std::vector<mimu::io::BroadTrial> trials;
  for (const std::string& path : mimu::eval::ListBroadTrials(dir)) {
    if (!trial_filter.empty() && path.find(trial_filter) == std::string::npos) continue;
    trials.push_back(mimu::io::ReadBroadMat(path));
  }
  std::vector<mimu::eval::BroadRunResult> runs;
  for (const std::string& method : methods) {
    mimu::eval::BroadRunResult run;
    run.method = method;
    const nlohmann::json p = ParamsFor(params, method);
    std::vector<mimu::eval::OrientationMetrics> all;
    for (const auto& trial : trials) {
      const auto t0 = std::chrono::steady_clock::now();
      const mimu::Trajectory est = mimu::filters::RunFilter(method, trial.imu, p);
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
  if (!json_out.empty()) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& run : runs) j.push_back(mimu::eval::ToJson(run));
    std::ofstream(json_out) << j.dump(2) << "\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "broad_filters: error: " << e.what() << "\n";
    return 1;
  }
}
