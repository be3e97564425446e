#include "eval/broad_runner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>

#include "core/error.h"
#include "core/parallel.h"
#include "eval/aligned_scoring.h"

namespace mimu::eval {
namespace {

/// Estimate timestamps must equal the IMU's; this absorbs decimal round trips of t only.
constexpr double kTimestampTolerance_s = 1e-9;

}  // namespace

std::vector<std::string> ListBroadTrials(const std::string& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) throw Error(dir + ": not a directory");
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    if (e.is_regular_file() && io::IsMatFile(e.path().string())) {
      files.push_back(e.path().string());
    }
  }
  if (ec) throw Error(dir + ": cannot list: " + ec.message());
  if (files.empty()) throw Error(dir + ": no BROAD .mat files");
  std::sort(files.begin(), files.end());
  return files;
}

OrientationMetrics ScoreBroadTrial(const io::BroadTrial& trial, const Trajectory& estimate,
                                   const BroadRunOptions& options) {
  const int n = trial.imu.size();
  if (estimate.size() != n) {
    throw Error(trial.name + ": estimate has " + std::to_string(estimate.size()) +
                " samples, the trial has " + std::to_string(n) +
                " (estimates must be on the IMU timestamps)");
  }
  for (int k = 0; k < n; ++k) {
    if (!(std::abs(estimate.t[k] - trial.imu.t[k]) <= kTimestampTolerance_s)) {
      throw Error(trial.name + ": estimate sample " + std::to_string(k) +
                  " is at t = " + std::to_string(estimate.t[k]) + " s, the IMU sample at " +
                  std::to_string(trial.imu.t[k]) + " s (no time shift is allowed)");
    }
  }
  const VecX mask = MovementMask(trial.reference, trial.name);
  const MatX3 omega = options.omega_from_gyro ? trial.imu.gyr : MatX3(0, 3);
  return ScoreOrientation(estimate, trial.reference, mask, omega, options.score);
}

OrientationMetrics ScoreBroadTrialAligned(const io::BroadTrial& trial, const Trajectory& estimate,
                                          const BroadRunOptions& options) {
  ScoreBroadTrial(trial, estimate, options);  // the same checks of the estimate
  const VecX movement = MovementMask(trial.reference, trial.name);
  const ScoringAlignment a = AlignForScoring(trial.imu, estimate, trial.reference, trial.reference,
                                             movement, trial.name + ": aligned scoring");
  const VecX mask = MovementMask(a.reference, trial.name);
  const MatX3 omega = options.omega_from_gyro ? trial.imu.gyr : MatX3(0, 3);
  OrientationMetrics m = ScoreOrientation(a.fit.corrected, a.reference, mask, omega, options.score);
  m.time_offset_removed = true;
  m.time_offset_s = a.lag.offset_s;
  m.constant_rotations_removed = true;
  m.earth_rotation_deg = a.fit.earth_rotvec * kRadToDeg;
  m.sensor_rotation_deg = a.fit.sensor_rotvec * kRadToDeg;
  return m;
}

namespace {

/// Runs and scores one trial (the shared body of both runners).
BroadTrialResult RunOneTrial(const io::BroadTrial& trial, const BroadEstimator& estimator,
                             const BroadRunOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const Trajectory estimate = estimator(trial);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  BroadTrialResult r;
  r.name = trial.name;
  r.metrics = ScoreBroadTrial(trial, estimate, options);
  if (options.aligned) r.aligned = ScoreBroadTrialAligned(trial, estimate, options);
  r.runtime_s = seconds;
  r.samples = trial.imu.size();
  return r;
}

void Progress(const BroadRunOptions& options, const std::string& method, const BroadTrialResult& r,
              int done, int total) {
  if (!options.progress) return;
  char secs[32];
  std::snprintf(secs, sizeof(secs), "%.2f s", r.runtime_s);
  options.progress(method + ": " + r.name + " (" + std::to_string(done) + "/" +
                   std::to_string(total) + ") " + secs);
}

void FinishRun(BroadRunResult* run) {
  std::vector<OrientationMetrics> all;
  for (const BroadTrialResult& t : run->trials) {
    all.push_back(t.metrics);
    run->total_runtime_s += t.runtime_s;
  }
  run->mean = MeanOfTrials(all);
  if (!run->trials.empty() && run->trials[0].aligned) {
    std::vector<OrientationMetrics> aligned;
    for (const BroadTrialResult& t : run->trials) aligned.push_back(*t.aligned);
    run->aligned_mean = MeanOfTrials(aligned);
  }
  run->mean_runtime_s = run->total_runtime_s / static_cast<double>(run->trials.size());
}

}  // namespace

BroadRunResult RunBroad(const std::string& dir, const std::string& method,
                        const BroadEstimator& estimator, const BroadRunOptions& options) {
  BroadRunResult run;
  run.method = method;
  std::vector<std::string> paths;
  for (const std::string& path : ListBroadTrials(dir)) {
    // The file name only: a directory name (a temp dir with a process id) must not match.
    if (std::filesystem::path(path).filename().string().find(options.path_contains) !=
        std::string::npos)
      paths.push_back(path);
  }
  if (paths.empty()) throw Error(dir + ": no trial matches '" + options.path_contains + "'");
  // One trial in memory at a time.
  for (const std::string& path : paths) {
    run.trials.push_back(RunOneTrial(io::ReadBroadMat(path), estimator, options));
    Progress(options, method, run.trials.back(), static_cast<int>(run.trials.size()),
             static_cast<int>(paths.size()));
  }
  FinishRun(&run);
  return run;
}

BroadRunResult RunBroadTrials(const std::vector<io::BroadTrial>& trials, const std::string& method,
                              const BroadEstimator& estimator, const BroadRunOptions& options) {
  if (trials.empty()) throw Error(method + ": no BROAD trials to run");
  BroadRunResult run;
  run.method = method;
  const int n = static_cast<int>(trials.size());
  run.trials.resize(trials.size());
  std::mutex mutex;
  int done = 0;
  ParallelFor(n, options.jobs, [&](int i) {
    run.trials[i] = RunOneTrial(trials[i], estimator, options);
    std::lock_guard<std::mutex> lock(mutex);
    Progress(options, method, run.trials[i], ++done, n);
  });
  FinishRun(&run);
  return run;
}

}  // namespace mimu::eval
