// eval/reference_quality.h: Spearman's rho on hand-derived cases, the comparison of runs, and
// the smoother as a reference keeping the trial's movement mask.
#include "eval/reference_quality.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/conventions.h"
#include "core/error.h"
#include "eval/metrics.h"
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

// Hand case: the reference is the identity and the estimate turns about z by a known angle per
// sample, so each sample's total error is that angle. Seven scored samples (of nine: one
// excluded by the mask, one by a NaN reference row) cut into 3 blocks in time order, sample i
// of the scored ones in block ⌊3i/7⌋ (3, 2, 2); the estimate's NaN sample is skipped without
// moving the blocks.
TEST(TotalErrorBlocksTest, EqualCountBlocksOverTheScoredSamples) {
  const int n = 9;
  Trajectory ref, est;
  ref.Resize(n);
  est.Resize(n);
  const double angle[n] = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9};
  for (int k = 0; k < n; ++k) {
    ref.t[k] = est.t[k] = 0.01 * k;
    ref.set_q(k, Quat::Identity());
    est.set_q(k, Quat(Eigen::AngleAxisd(angle[k], Vec3::UnitZ())));
  }
  VecX mask = VecX::Ones(n);
  mask[0] = 0.0;                                // not scored
  ref.q_wxyz.row(4).setConstant(std::nan(""));  // a gap in the reference
  est.q_wxyz.row(8).setConstant(std::nan(""));  // the estimate's own NaN
  // Scored: samples 1, 2, 3, 5, 6, 7, 8 -> blocks {1, 2, 3}, {5, 6}, {7, 8}.
  const std::optional<ErrorBlocks> blocks = TotalErrorBlocks(est, ref, mask, 3);
  ASSERT_TRUE(blocks.has_value());
  const ErrorBlocks& b = *blocks;
  ASSERT_EQ(b.sum_sq.size(), 3u);
  EXPECT_EQ(b.count, (std::vector<int>{3, 2, 1}));  // sample 8 skipped
  EXPECT_NEAR(b.sum_sq[0], 0.04 + 0.09 + 0.16, 1e-12);
  EXPECT_NEAR(b.sum_sq[1], 0.36 + 0.49, 1e-12);
  EXPECT_NEAR(b.sum_sq[2], 0.64, 1e-12);
  // The blocks hold the samples ScoreOrientation scores: the same total RMSE.
  const OrientationMetrics m = ScoreOrientation(est, ref, mask, MatX3::Zero(n, 3));
  EXPECT_NEAR(std::sqrt((0.29 + 0.85 + 0.64) / 6.0) * kRadToDeg, m.all.total_deg, 1e-9);
  EXPECT_THROW(TotalErrorBlocks(est, ref, mask, 1), Error);
  EXPECT_FALSE(TotalErrorBlocks(est, ref, mask, 8).has_value());  // 7 scored samples
  EXPECT_THROW(TotalErrorBlocks(est, ref, VecX::Ones(n - 1), 3), Error);
}

TEST(DifferenceOfRmseTest, HandDerivedJackknife) {
  // a: errors 2 and 0 rad in two blocks, b: 1 and 1. RMSE √2 against 1; leaving out block 1
  // gives 0 − 1, leaving out block 2 gives 2 − 1: SE = √((2 − 1)/2 · (1 + 1)) = 1 rad.
  const ErrorBlocks a{{4.0, 0.0}, {1, 1}}, b{{1.0, 1.0}, {1, 1}};
  const RmseDifference d = DifferenceOfRmse(a, b);
  EXPECT_NEAR(d.diff_deg, (std::sqrt(2.0) - 1.0) * kRadToDeg, 1e-9);
  EXPECT_NEAR(d.se_deg, kRadToDeg, 1e-9);
  // Every block alike: the difference is the same whichever block is left out, SE 0.
  const ErrorBlocks c{{1.0, 1.0, 1.0}, {1, 1, 1}}, h{{0.25, 0.25, 0.25}, {1, 1, 1}};
  const RmseDifference e = DifferenceOfRmse(c, h);
  EXPECT_NEAR(e.diff_deg, 0.5 * kRadToDeg, 1e-9);
  EXPECT_NEAR(e.se_deg, 0.0, 1e-9);
  EXPECT_THROW(DifferenceOfRmse(a, c), Error);  // 2 against 3 blocks
  // An estimate with no sample once block 1 is left out: no RMSE there, so no SE either.
  const RmseDifference empty = DifferenceOfRmse(ErrorBlocks{{1.0, 0.0}, {1, 0}}, b);
  EXPECT_NEAR(empty.diff_deg, 0.0, 1e-12);  // 1 rad against 1 rad over all blocks
  EXPECT_TRUE(std::isnan(empty.se_deg));
}

// Three methods: x is well below y and z (0.61 and 0.72 rad against 2 SE of 0.41 and 0.48 rad:
// ordered by the trial); y and z alternate block by block, 0.12 rad apart in RMSE against an
// SE of 0.45 rad (not ordered). The
// smoother swaps y and z (discordant, not ordered), then also x and y (discordant, ordered).
TEST(AddPairDeterminacyTest, CountsDiscordantPairsTheTrialOrders) {
  const ErrorBlocks x{{0.01, 0.01, 0.01, 0.01}, {1, 1, 1, 1}};
  const ErrorBlocks y{{1.0, 0.0, 1.0, 0.0}, {1, 1, 1, 1}};    // RMSE √0.5 = 0.707 rad
  const ErrorBlocks z{{0.0, 1.36, 0.0, 1.36}, {1, 1, 1, 1}};  // RMSE √0.68 = 0.825 rad
  std::map<std::string, std::map<std::string, ErrorBlocks>> blocks;
  blocks["trial"] = {{"x", x}, {"y", y}, {"z", z}};
  ReferenceQualityRow row;
  row.trial = "trial";
  row.methods = {"x", "y", "z"};
  row.rmse_optical = {0.1 * kRadToDeg, std::sqrt(0.5) * kRadToDeg, std::sqrt(0.68) * kRadToDeg};
  row.rmse_smoother = {0.1, 0.9, 0.8};  // y and z swapped
  ReferenceQualityRow other = row;
  other.trial = "other";  // no blocks: left as not computed
  std::vector<ReferenceQualityRow> rows = {row, other};
  AddPairDeterminacy(rows, blocks);
  EXPECT_EQ(rows[0].pairs_ordered, 2);  // (x, y) and (x, z)
  EXPECT_EQ(rows[0].pairs_discordant, 1);
  EXPECT_EQ(rows[0].pairs_discordant_ordered, 0);
  EXPECT_EQ(rows[1].pairs_discordant, -1);
  // The row without blocks reads "-" in the pair columns; the totals are the other row's.
  const std::string partial = FormatReferenceQuality(rows);
  const size_t other_at = partial.find("\nother");
  ASSERT_NE(other_at, std::string::npos) << partial;
  const size_t other_end = partial.find('\n', other_at + 1);
  const std::string other_line = partial.substr(other_at + 1, other_end - other_at - 1);
  EXPECT_EQ(other_line.find("/3"), std::string::npos) << other_line;
  EXPECT_NE(other_line.find(" - "), std::string::npos) << other_line;
  EXPECT_NE(partial.find("2/3"), std::string::npos) << partial;
  rows[0].rmse_smoother = {1.0, 0.9, 0.8};  // x now last: (x, y) and (x, z) discordant too
  AddPairDeterminacy(rows, blocks);
  EXPECT_EQ(rows[0].pairs_discordant, 3);
  EXPECT_EQ(rows[0].pairs_discordant_ordered, 2);
  const nlohmann::json j = ToJson(rows);
  EXPECT_EQ(j[0]["pairs"], 3);
  EXPECT_EQ(j[0]["pairs_ordered_by_trial"], 2);
  EXPECT_EQ(j[0]["pairs_discordant_ordered_by_trial"], 2);
  EXPECT_FALSE(j[1].contains("pairs"));
  const std::string table = FormatReferenceQuality(rows);
  EXPECT_NE(table.find("pairs ordered by trial"), std::string::npos) << table;
  EXPECT_NE(table.find("2/3"), std::string::npos) << table;
  blocks["trial"].erase("z");
  EXPECT_THROW(AddPairDeterminacy(rows, blocks), Error);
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
