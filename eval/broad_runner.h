// Runs an orientation estimator over the BROAD trials of a directory and scores each trial as
// the dataset defines it: estimate on the IMU timestamps (q_k after gyro sample k, no time
// shift), RMSE over the movement phase, NaN reference rows skipped and counted. Method
// dispatch (which filter or smoother) is the caller's: it passes a callback.
#ifndef MIMU_EVAL_BROAD_RUNNER_H_
#define MIMU_EVAL_BROAD_RUNNER_H_

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/io/broad_mat.h"
#include "core/types.h"
#include "eval/metrics.h"

namespace mimu::eval {

/// An estimator: the orientation q_ES at every IMU timestamp of the trial.
using BroadEstimator = std::function<Trajectory(const io::BroadTrial&)>;

struct BroadRunOptions {
  /// Heading-offset removal (6-axis methods) and the static/dynamic threshold.
  ScoreOptions score;
  /// Angular velocity for the static/dynamic split: true = the gyro log (the paper's choice,
  /// Section 3.1: "angular velocity measured by the MIMU"), false = from the reference.
  bool omega_from_gyro = true;
  /// RunBroad: only the trials whose file name (not its directory) contains this (empty: all),
  /// e.g. a --trials option.
  std::string path_contains;
  /// Also score every trial aligned (eval/aligned_scoring.h), beside the as-given figures.
  bool aligned = false;
  /// RunBroadTrials: trials run in parallel on this many threads (results identical for any
  /// value; runtimes then include the contention). Default 1.
  int jobs = 1;
  /// Called after each trial with a line such as "iecf: 07_undisturbed_fast_rotation_B
  /// (3/14) 0.05 s"; calls are serialised. Empty: silent.
  std::function<void(const std::string&)> progress;
};

struct BroadTrialResult {
  std::string name;  ///< file stem, e.g. "07_undisturbed_fast_rotation_B"
  OrientationMetrics metrics;
  /// The aligned scores (BroadRunOptions::aligned), else empty.
  std::optional<OrientationMetrics> aligned;
  double runtime_s = 0.0;  ///< wall time of the estimator call alone (file reading excluded)
  int samples = 0;         ///< IMU samples of the trial
};

struct BroadRunResult {
  std::string method;
  std::vector<BroadTrialResult> trials;            ///< sorted by name
  OrientationMetrics mean;                         ///< MeanOfTrials() of the trials' metrics
  std::optional<OrientationMetrics> aligned_mean;  ///< ... of their aligned scores
  double mean_runtime_s = 0.0;
  double total_runtime_s = 0.0;
};

/// The .mat files of a directory, sorted by name. Throws mimu::Error when the directory is
/// missing or holds none.
std::vector<std::string> ListBroadTrials(const std::string& dir);

/// Scores one estimate of one trial. Throws mimu::Error (naming the trial) when the estimate
/// is not on the IMU timestamps.
OrientationMetrics ScoreBroadTrial(const io::BroadTrial& trial, const Trajectory& estimate,
                                   const BroadRunOptions& options = {});
/// The same, aligned (eval/aligned_scoring.h; the lag and the rotations in the metrics).
OrientationMetrics ScoreBroadTrialAligned(const io::BroadTrial& trial, const Trajectory& estimate,
                                          const BroadRunOptions& options = {});

/// Reads every trial of `dir` (ListBroadTrials, filtered by options.path_contains), runs
/// `estimator` on it and scores it. Throws mimu::Error "<dir>: no trial matches '<filter>'"
/// when the filter leaves none.
BroadRunResult RunBroad(const std::string& dir, const std::string& method,
                        const BroadEstimator& estimator, const BroadRunOptions& options = {});

/// Runs `estimator` on already loaded trials (in the given order) and scores each; for
/// comparing several methods on the same trials without reading the files once per method.
BroadRunResult RunBroadTrials(const std::vector<io::BroadTrial>& trials, const std::string& method,
                              const BroadEstimator& estimator, const BroadRunOptions& options = {});

}  // namespace mimu::eval

#endif  // MIMU_EVAL_BROAD_RUNNER_H_
