// eval/reference_quality.h: Spearman's rho on hand-derived cases, the comparison of runs, and
// the smoother as a reference keeping the trial's movement mask.
#include "eval/reference_quality.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/conventions.h"
#include "core/error.h"
#include "sim/scenarios.h"

namespace mimu::eval {
namespace {

TEST(SpearmanRhoTest, HandDerivedCases) {
  EXPECT_DOUBLE_EQ(SpearmanRho({1, 2, 3, 4}, {10, 20, 30, 40}), 1.0);
  EXPECT_DOUBLE_EQ(SpearmanRho({1, 2, 3, 4}, {4, 3, 2, 1}), -1.0);
  // One swap among 4: 1 − 6 Σd² / (n (n² − 1)) = 1 − 6 · 2 / 60 = 0.8.
  EXPECT_NEAR(SpearmanRho({1, 2, 3, 4}, {1, 3, 2, 4}), 0.8, 1e-12);
  // A tie: ranks (1, 2.5, 2.5, 4) against (1, 2, 3, 4): 4.5 / √(4.5 · 5).
  EXPECT_NEAR(SpearmanRho({1, 2, 2, 3}, {1, 2, 3, 4}), 4.5 / std::sqrt(22.5), 1e-12);
  EXPECT_TRUE(std::isnan(SpearmanRho({1, 1, 1}, {1, 2, 3})));
  EXPECT_TRUE(std::isnan(SpearmanRho({1}, {2})));
  EXPECT_THROW(SpearmanRho({1, 2}, {1, 2, 3}), Error);
}

BroadRunResult OneTrialRun(const std::string& method, double total_deg, double heading_deg = 0.0,
                           double inclination_deg = 0.0) {
  BroadRunResult r;
  r.method = method;
  BroadTrialResult t;
  t.name = "trial";
  t.metrics.all.total_deg = total_deg;
  t.metrics.all.heading_deg = heading_deg;
  t.metrics.all.inclination_deg = inclination_deg;
  r.trials.push_back(t);
  return r;
}

TEST(CompareReferencesTest, RanksAndDifferencesPerTrial) {
  const std::vector<BroadRunResult> optical = {
      OneTrialRun("a", 1.0, 0.8, 0.5), OneTrialRun("b", 2.0, 1.8, 0.7), OneTrialRun("c", 3.0)};
  const std::vector<BroadRunResult> smoother = {
      OneTrialRun("a", 1.5, 1.2, 0.4), OneTrialRun("b", 1.0, 0.9, 0.7), OneTrialRun("c", 3.5)};
  const std::vector<ReferenceQualityRow> rows = CompareReferences(optical, smoother, false);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].trial, "trial");
  // Ranks (1, 2, 3) against (2, 1, 3): 1 − 6 · 2 / 24 = 0.5; |d| = (0.5 + 1 + 0.5) / 3.
  EXPECT_NEAR(rows[0].spearman_rho, 0.5, 1e-12);
  EXPECT_NEAR(rows[0].mean_abs_diff_deg, 2.0 / 3.0, 1e-12);
  // Heading |d| = (0.4 + 0.9 + 0) / 3, inclination (0.1 + 0 + 0) / 3.
  EXPECT_NEAR(rows[0].mean_abs_diff_heading_deg, 1.3 / 3.0, 1e-12);
  EXPECT_NEAR(rows[0].mean_abs_diff_inclination_deg, 0.1 / 3.0, 1e-12);
  const nlohmann::json j = ToJson(rows);
  EXPECT_NEAR(j[0]["mean_abs_diff_heading_deg"].get<double>(), 1.3 / 3.0, 1e-12);
  EXPECT_NEAR(j[0]["mean_abs_diff_inclination_deg"].get<double>(), 0.1 / 3.0, 1e-12);
  // The table names the two parts, with the mean row.
  const std::string table = FormatReferenceQuality(rows);
  EXPECT_NE(table.find("|d| heading"), std::string::npos);
  EXPECT_NE(table.find("0.43"), std::string::npos);
  EXPECT_THROW(CompareReferences(optical, smoother, true), Error);  // no aligned scores
  EXPECT_THROW(CompareReferences(optical, {OneTrialRun("a", 1.0)}, false), Error);
}

TEST(WithSmootherReferenceTest, KeepsTheMovementMaskAndChecksTheLength) {
  io::BroadTrial trial;
  trial.name = "t";
  trial.imu.t = VecX::LinSpaced(4, 0.0, 0.3);
  trial.imu.gyr = MatX3::Zero(4, 3);
  trial.imu.acc = MatX3::Zero(4, 3);
  trial.reference.Resize(4);
  trial.reference.t = trial.imu.t;
  VecX movement(4);
  movement << 0, 1, 1, 0;
  trial.reference.extra.Set("movement", movement);
  Trajectory smoothed;
  smoothed.Resize(4);
  smoothed.t = trial.imu.t;
  smoothed.q_wxyz.row(2) << 0.0, 1.0, 0.0, 0.0;
  const io::BroadTrial s = WithSmootherReference(trial, smoothed);
  EXPECT_EQ(*s.reference.extra.Find("movement"), movement);
  EXPECT_EQ(s.reference.q_wxyz(2, 1), 1.0);
  smoothed.Resize(3);
  EXPECT_THROW(WithSmootherReference(trial, smoothed), Error);
}

// The simulator's alignment log (rotation about every axis, rest at both ends, clean field) as
// a BROAD trial whose "optical" reference is the truth seen from another world and another
// cluster: K_w ⊗ q_true ⊗ K_s with known constant rotations. The alignment must carry it back
// onto the truth (the world from the IMU's own gravity and field), whatever K_w and K_s are.
TEST(WithAlignedOpticalReferenceTest, RemovesTheOpticalWorldAndClusterRotations) {
  const sim::SimOutput out = sim::RunScenario(sim::Scenario::kAlignment, 3);
  io::BroadTrial trial;
  trial.name = "sim_alignment";
  trial.imu = out.true_calibration.Apply(out.imu);
  trial.reference = out.truth;
  const Quat k_w(Eigen::AngleAxisd(1.9, Vec3(0.2, -0.4, 1.0).normalized()));
  const Quat k_s(Eigen::AngleAxisd(0.7, Vec3(1.0, 0.5, -0.3).normalized()));
  for (int k = 0; k < trial.reference.size(); ++k) {
    trial.reference.set_q(k, (k_w * out.truth.q(k) * k_s).normalized());
  }
  trial.reference.extra.Set("movement", VecX::Ones(trial.reference.size()));
  calib::AlignmentResult fit;
  const io::BroadTrial aligned = WithAlignedOpticalReference(trial, &fit);
  ASSERT_EQ(aligned.reference.size(), trial.reference.size());
  EXPECT_EQ(*aligned.reference.extra.Find("movement"), *trial.reference.extra.Find("movement"));
  // Before: the rotations K_w, K_s (> 40° off); after: the alignment's own error (the field's
  // heading over clean samples and the gyro's body fit), a fraction of a degree.
  double worst_before = 0.0, worst_after = 0.0;
  int finite = 0;
  for (int k = 0; k < trial.reference.size(); k += 10) {
    worst_before = std::max(worst_before, AngleBetween(trial.reference.q(k), out.truth.q(k)));
    if (aligned.reference.q_wxyz.row(k).hasNaN()) continue;
    ++finite;
    worst_after = std::max(worst_after, AngleBetween(aligned.reference.q(k), out.truth.q(k)));
  }
  EXPECT_GT(worst_before * kRadToDeg, 40.0);
  EXPECT_GT(finite, trial.reference.size() / 10 - 20);
  EXPECT_LT(worst_after * kRadToDeg, 0.5);
  EXPECT_LT(std::abs(fit.body.time_offset_s), 2e-3);
}

}  // namespace
}  // namespace mimu::eval
