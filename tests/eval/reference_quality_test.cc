// eval/reference_quality.h: Spearman's rho on hand-derived cases, the comparison of runs, and
// the smoother as a reference keeping the trial's movement mask.
#include "eval/reference_quality.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"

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

BroadRunResult OneTrialRun(const std::string& method, double total_deg) {
  BroadRunResult r;
  r.method = method;
  BroadTrialResult t;
  t.name = "trial";
  t.metrics.all.total_deg = total_deg;
  r.trials.push_back(t);
  return r;
}

TEST(CompareReferencesTest, RanksAndDifferencesPerTrial) {
  const std::vector<BroadRunResult> optical = {OneTrialRun("a", 1.0), OneTrialRun("b", 2.0),
                                               OneTrialRun("c", 3.0)};
  const std::vector<BroadRunResult> smoother = {OneTrialRun("a", 1.5), OneTrialRun("b", 1.0),
                                                OneTrialRun("c", 3.5)};
  const std::vector<ReferenceQualityRow> rows = CompareReferences(optical, smoother, false);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].trial, "trial");
  // Ranks (1, 2, 3) against (2, 1, 3): 1 − 6 · 2 / 24 = 0.5; |d| = (0.5 + 1 + 0.5) / 3.
  EXPECT_NEAR(rows[0].spearman_rho, 0.5, 1e-12);
  EXPECT_NEAR(rows[0].mean_abs_diff_deg, 2.0 / 3.0, 1e-12);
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

}  // namespace
}  // namespace mimu::eval
