#include "eval/broad_runner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "core/error.h"
#include "tests/test_util.h"

namespace mimu::eval {
namespace {

constexpr double kTol = 1e-9;  // degrees
constexpr char kTrialA[] = "07_undisturbed_fast_rotation_B";
constexpr char kTrialB[] = "02_undisturbed_slow_rotation_B";

/// A directory with symlinks to two BROAD trials (listed in reverse so sorting is tested).
std::string TwoTrialDir(const std::string& tag = "broad_runner") {
  const std::string dir = mimu::testing::MakeTempDir(tag);
  for (const char* stem : {kTrialA, kTrialB}) {
    std::filesystem::create_symlink(mimu::testing::BroadTrialPath(stem), dir + "/" + stem + ".mat");
  }
  return dir;
}

/// Estimator returning the reference rotated by `deg` about the earth z axis, with the reference
/// gaps filled by identity so that the estimate itself is complete.
BroadEstimator RotatedReference(double deg) {
  return [deg](const io::BroadTrial& trial) {
    Trajectory est = trial.reference;
    est.extra.columns.clear();
    const Quat rz = QuatFromYaw(deg * kDegToRad);
    for (int k = 0; k < est.size(); ++k) {
      est.set_q(k, est.q_wxyz.row(k).hasNaN() ? Quat::Identity() : Quat(rz * trial.reference.q(k)));
    }
    return est;
  };
}

TEST(BroadRunnerTest, PathFilterSelectsTrialsAndRejectsAnEmptySelection) {
  MIMU_SKIP_WITHOUT_BROAD(kTrialA);
  MIMU_SKIP_WITHOUT_BROAD(kTrialB);
  // The directory's own name contains the filter: only file names may match (a temp dir named
  // with a process id such as 12307 once made "07_" select both trials).
  const std::string dir = TwoTrialDir("runner_07_");
  BroadRunOptions options;
  options.path_contains = "07_";
  const BroadRunResult run = RunBroad(dir, "rotated10", RotatedReference(10.0), options);
  ASSERT_EQ(run.trials.size(), 1u);
  EXPECT_EQ(run.trials[0].name, kTrialA);
  options.path_contains = "no_such_trial";
  try {
    RunBroad(dir, "rotated10", RotatedReference(10.0), options);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), dir + ": no trial matches 'no_such_trial'");
  }
}

TEST(BroadRunnerTest, ScoresEveryTrialSortedWithKnownHeadingError) {
  MIMU_SKIP_WITHOUT_BROAD(kTrialA);
  MIMU_SKIP_WITHOUT_BROAD(kTrialB);
  const std::string dir = TwoTrialDir();
  const BroadRunResult run = RunBroad(dir, "rotated10", RotatedReference(10.0));
  ASSERT_EQ(run.trials.size(), 2u);
  EXPECT_EQ(run.trials[0].name, kTrialB);  // "02_..." sorts before "07_..."
  EXPECT_EQ(run.trials[1].name, kTrialA);
  EXPECT_EQ(run.method, "rotated10");
  for (const auto& t : run.trials) {
    SCOPED_TRACE(t.name);
    // q_err = Rz(10°) on every scored sample: total = heading = yaw = 10°, inclination 0.
    EXPECT_NEAR(t.metrics.all.total_deg, 10.0, kTol);
    EXPECT_NEAR(t.metrics.all.heading_deg, 10.0, kTol);
    EXPECT_NEAR(t.metrics.all.inclination_deg, 0.0, kTol);
    EXPECT_NEAR(t.metrics.all.yaw_deg, 10.0, 1e-6);
    EXPECT_GT(t.metrics.all.samples, 10000);
    EXPECT_EQ(t.metrics.all.samples + t.metrics.reference_nan_skipped, t.metrics.samples_in_mask);
    EXPECT_EQ(t.metrics.static_.samples + t.metrics.dynamic.samples, t.metrics.all.samples);
    EXPECT_GE(t.runtime_s, 0.0);
    EXPECT_GT(t.samples, t.metrics.samples_in_mask);
  }
  EXPECT_NEAR(run.mean.all.total_deg, 10.0, kTol);
  EXPECT_NEAR(run.mean_runtime_s, run.total_runtime_s / 2, 1e-12);
  // Heading-offset removal (6-axis scoring) takes the 10° out and reports it.
  BroadRunOptions opt;
  opt.score.remove_heading_offset = true;
  const BroadRunResult run6 = RunBroad(dir, "rotated10", RotatedReference(10.0), opt);
  EXPECT_NEAR(run6.trials[0].metrics.heading_offset_deg, 10.0, kTol);
  EXPECT_NEAR(run6.mean.all.total_deg, 0.0, 1e-6);
  std::filesystem::remove_all(dir);
}

TEST(BroadRunnerTest, MovementMaskSelectsTheMovementPhase) {
  MIMU_SKIP_WITHOUT_BROAD(kTrialA);
  const io::BroadTrial trial = io::ReadBroadMat(mimu::testing::BroadTrialPath(kTrialA));
  // Error of 30° outside the movement phase only: it must not count.
  Trajectory est = RotatedReference(0.0)(trial);
  const VecX& movement = *trial.reference.extra.Find("movement");
  for (int k = 0; k < est.size(); ++k) {
    if (movement[k] == 0.0) est.set_q(k, QuatFromYaw(30.0 * kDegToRad) * est.q(k));
  }
  const OrientationMetrics m = ScoreBroadTrial(trial, est);
  EXPECT_NEAR(m.all.total_deg, 0.0, 1e-6);
  EXPECT_EQ(m.samples_in_mask, static_cast<int>(movement.sum()));
}

TEST(BroadRunnerTest, EstimateOffTheImuTimestampsIsAnError) {
  MIMU_SKIP_WITHOUT_BROAD(kTrialA);
  const io::BroadTrial trial = io::ReadBroadMat(mimu::testing::BroadTrialPath(kTrialA));
  Trajectory est = RotatedReference(0.0)(trial);
  Trajectory shifted = est;
  shifted.t.array() += 1.0 / trial.sampling_rate_hz;  // one sample late
  EXPECT_THROW(ScoreBroadTrial(trial, shifted), Error);
  Trajectory shorter = est;
  shorter.t.conservativeResize(est.size() - 1);
  shorter.q_wxyz.conservativeResize(est.size() - 1, 4);
  try {
    ScoreBroadTrial(trial, shorter);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(kTrialA), std::string::npos) << e.what();
  }
}

TEST(BroadRunnerTest, DirectoryErrors) {
  const std::string dir = mimu::testing::MakeTempDir("broad_empty");
  EXPECT_THROW(ListBroadTrials(dir), Error);
  EXPECT_THROW(ListBroadTrials(dir + "/missing"), Error);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace mimu::eval
