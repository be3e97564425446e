// Where `mimu smooth`'s time goes: the CLI's path (read the log, Smooth(), write the trajectory
// CSV and the summary JSON) on one trial, --runs times (default 5), with the median wall time
// end to end and each stage's median seconds and share of it (SmootherSummary::stage_times
// plus reading and writing, timed here). Then, unless --long 0, Smooth() alone on the log
// repeated forward to --long times its samples (default 4), against Smooth() on the log itself
// (issue 5: 4x the samples in <= 4.5x the time), with that run's stages.
//
//   smooth_stages [--input LOG] [--runs N] [--long K] [--params SMOOTHER.json]
//
// The default input is BROAD trial 07_undisturbed_fast_rotation_B in eval::DefaultBroadDir().
// Shares are of the median end-to-end time, so they need not add up to exactly 100 %. The heap
// is set up as `mimu smooth` sets it (core/heap.h); process start-up (a few ms) is not
// included, the CLI's own wall time is in docs/tuning.md.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "bench/smoother/repeat_log.h"
#include "core/heap.h"
#include "core/io/broad_mat.h"
#include "core/io/csv.h"
#include "core/io/json_io.h"
#include "core/params_json.h"
#include "core/signal.h"
#include "eval/data_paths.h"
#include "smoother/smoother.h"

namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// One run's stage times, s, in print order (the first is reading, the last writing).
using Row = std::vector<std::pair<std::string, double>>;

Row StageRow(double read_s, const mimu::smoother::SmootherSummary& s, double write_s) {
  const mimu::smoother::StageTimes& t = s.stage_times;
  return {{"read log", read_s},
          {"self-calibration (tests)", t.self_calibration},
          {"prepare magnetometer (latency)", t.prepare_magnetometer},
          {"initialise (knots, init filter)", t.initialise},
          {"rest detection", t.rest},
          {"preintegration", t.preintegration},
          {"init magnetometer", t.init_magnetometer},
          {"build problem (+ teardown)", t.build_problem},
          {"solve (Ceres)", t.solve},
          {"detect disturbances", t.detect_disturbances},
          {"result (trajectory, summary)", t.result},
          {"write CSV + summary", write_s}};
}

}  // namespace

int main(int argc, char** argv) {
  mimu::PrepareHeapForOneShotRun();
  CLI::App app{"Stage times of mimu smooth's path on one log"};
  std::string input = mimu::eval::DefaultBroadDir() + "/07_undisturbed_fast_rotation_B.mat";
  int runs = 5;
  int long_factor = 4;
  std::string params_path;
  app.add_option("--input", input, "IMU log (.csv or BROAD .mat)")->capture_default_str();
  app.add_option("--runs", runs, "runs; medians are reported")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--long", long_factor, "also time Smooth() on K times the samples (0: no)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--params", params_path, "smoother params JSON (as mimu smooth --params)")
      ->check(CLI::ExistingFile);
  CLI11_PARSE(app, argc, argv);

  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("mimu_smooth_stages_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string out_csv = (dir / "trajectory.csv").string();
  const std::string out_json = (dir / "summary.json").string();
  const mimu::smoother::SmootherParams params =
      params_path.empty() ? mimu::smoother::SmootherParams()
                          : mimu::io::ParamsFromJson<mimu::smoother::SmootherParams>(
                                mimu::io::ReadJsonFile(params_path), params_path);

  std::vector<Row> rows;
  std::vector<double> wall, smooth_wall;
  int samples = 0, iterations = 0;
  for (int r = 0; r < runs; ++r) {
    const auto t0 = Clock::now();
    const mimu::ImuLog log = mimu::io::ReadImuAny(input);
    const double read_s = Since(t0);
    const mimu::smoother::SmootherResult res = mimu::smoother::Smooth(log, params);
    const auto t1 = Clock::now();
    mimu::io::WriteTrajectoryCsv(out_csv, res.trajectory);
    mimu::io::Json summary = mimu::io::WriteParams(res.summary);
    summary["input"] = input;
    summary["samples"] = log.size();
    summary["params"] = mimu::io::WriteParams(params);
    mimu::io::WriteJsonFile(out_json, summary);
    const double write_s = Since(t1);
    wall.push_back(Since(t0));
    smooth_wall.push_back(res.summary.total_time_s);
    rows.push_back(StageRow(read_s, res.summary, write_s));
    samples = log.size();
    iterations = res.summary.iterations;
  }
  std::filesystem::remove_all(dir);

  const double wall_med = mimu::Median(wall);
  std::printf("%s: %d samples, %d run(s), num_threads %d\n", input.c_str(), samples, runs,
              params.solver.num_threads);
  std::printf("%-34s %10s %8s\n", "stage", "median [s]", "share");
  for (size_t k = 0; k < rows[0].size(); ++k) {
    std::vector<double> v;
    for (const Row& row : rows) v.push_back(row[k].second);
    const double m = mimu::Median(v);
    std::printf("%-34s %10.4f %7.1f %%\n", rows[0][k].first.c_str(), m, 100.0 * m / wall_med);
  }
  std::printf("%-34s %10.4f\n", "Smooth() (total_time_s)", mimu::Median(smooth_wall));
  std::printf("%-34s %10d\n", "iterations (all solves)", iterations);
  std::printf("%-34s %10.4f\n", "end to end (read, smooth, write)", wall_med);

  if (long_factor > 0) {
    const mimu::ImuLog base = mimu::io::ReadImuAny(input);
    const mimu::ImuLog big = mimu::bench::RepeatForward(base, long_factor * base.size());
    std::vector<double> big_wall;
    std::vector<Row> big_rows;
    int big_iterations = 0;
    for (int r = 0; r < runs; ++r) {
      const mimu::smoother::SmootherSummary s = mimu::smoother::Smooth(big, params).summary;
      big_wall.push_back(s.total_time_s);
      big_rows.push_back(StageRow(0.0, s, 0.0));
      big_iterations = s.iterations;
    }
    const double small_med = mimu::Median(smooth_wall), big_med = mimu::Median(big_wall);
    std::printf(
        "\nSmooth() on %dx the samples (%d, repeated forward, %d iterations): median "
        "%.4f s, %.2fx the time of %d samples (target <= %.1fx for 4x)\n",
        long_factor, big.size(), big_iterations, big_med, big_med / small_med, base.size(), 4.5);
    // Its stages (no reading or writing: the log is built in memory).
    for (size_t k = 1; k + 1 < big_rows[0].size(); ++k) {
      std::vector<double> v;
      for (const Row& row : big_rows) v.push_back(row[k].second);
      const double m = mimu::Median(v);
      std::printf("  %-32s %10.4f %7.1f %%\n", big_rows[0][k].first.c_str(), m,
                  100.0 * m / big_med);
    }
  }
  return 0;
}
