// The smoother on real data (BROAD; Laidig et al., Data 6(7):72, 2021, CC BY 4.0), scored as
// the dataset defines it (eval/broad_runner: RMSE over the movement phase, estimate on the IMU
// timestamps, no time shift). Bounds:
//   - full undisturbed trials 02 and 07 (skipped without ../shared/broad): no worse than
//     offline VQF's figure on the same file + 0.3° (issue 5's per-trial criterion; VQF figures
//     from ../shared/broad/README.md);
//   - the committed 25 s excerpt of trial 07 (data/broad_excerpt, always runs): below VQF's
//     full-trial figure + 0.3° as well, and better than the smoother's own initialisation
//     filter on the same samples.
// Measured on this machine when written, total RMSE: 02 0.84–0.92°, 07 1.32–1.33°; excerpt
// 1.71° (Mahony, the initialisation, 2.58°; best online 9-axis filter, EKF, 1.89°).
#include <gtest/gtest.h>

#include <ostream>
#include <string>

#include "core/io/broad_mat.h"
#include "core/io/csv.h"
#include "eval/broad_runner.h"
#include "eval/metrics.h"
#include "filters/filter.h"
#include "smoother/smoother.h"
#include "tests/test_util.h"

namespace mimu::smoother {
namespace {

/// Issue 5: no trial worse than offline VQF's figure for it + this, deg.
constexpr double kVqfMarginDeg = 0.3;

struct BroadCase {
  std::string trial;
  double vqf_offline_total_deg;  ///< ../shared/broad/README.md, "Reference figures"
};

void PrintTo(const BroadCase& c, std::ostream* os) { *os << c.trial; }

class SmootherBroadTest : public ::testing::TestWithParam<BroadCase> {};

TEST_P(SmootherBroadTest, TotalRmseWithinOfflineVqfPlusMargin) {
  const BroadCase& c = GetParam();
  MIMU_SKIP_WITHOUT_BROAD(c.trial);
  const io::BroadTrial trial = io::ReadBroadMat(mimu::testing::BroadTrialPath(c.trial));
  const SmootherResult result = Smooth(trial.imu);
  EXPECT_TRUE(result.summary.usable) << result.summary.brief_report;
  const eval::OrientationMetrics m = eval::ScoreBroadTrial(trial, result.trajectory);
  EXPECT_GT(m.all.samples, trial.imu.size() / 2);
  EXPECT_LE(m.all.total_deg, c.vqf_offline_total_deg + kVqfMarginDeg)
      << "heading " << m.all.heading_deg << ", inclination " << m.all.inclination_deg;
}

INSTANTIATE_TEST_SUITE_P(Trials, SmootherBroadTest,
                         ::testing::Values(BroadCase{"02_undisturbed_slow_rotation_B", 1.01},
                                           BroadCase{"07_undisturbed_fast_rotation_B", 1.71}),
                         [](const auto& info) { return info.param.trial.substr(0, 2); });

std::string ExcerptPath(const char* file) {
  return std::string(MIMU_SOURCE_DIR) + "/data/broad_excerpt/" + file;
}

TEST(SmootherBroadExcerptTest, TotalRmseOnTheCommittedExcerpt) {
  // data/broad_excerpt/README.md: samples 5000–12142 of trial 07, 9 s of rest then 16 s of
  // fast rotation (4570 movement samples), no reference gaps.
  const ImuLog imu = io::ReadImuCsv(ExcerptPath("imu.csv"));
  const Trajectory ref = io::ReadTrajectoryCsv(ExcerptPath("reference.csv"));
  ASSERT_EQ(ref.t, imu.t);
  const VecX movement = eval::MovementMask(ref, "reference.csv");
  const SmootherResult result = Smooth(imu);
  const eval::OrientationMetrics m =
      eval::ScoreOrientation(result.trajectory, ref, movement, imu.gyr);
  EXPECT_EQ(m.all.samples, 4570);
  // Offline VQF scores 1.71° on the whole trial 07 (which has a longer rest before and after
  // the movement); the excerpt is the harder case, yet the margin must still hold.
  EXPECT_LE(m.all.total_deg, 1.71 + kVqfMarginDeg)
      << "heading " << m.all.heading_deg << ", inclination " << m.all.inclination_deg;
  // Seeing the whole log, the smoother improves on the online filter it starts from.
  const SmootherParams defaults;
  const filters::FilterConfig init_config = filters::DefaultFilterConfig(defaults.init_filter);
  const eval::OrientationMetrics init =
      eval::ScoreOrientation(filters::RunFilter(init_config, imu), ref, movement, imu.gyr);
  EXPECT_LT(m.all.total_deg, init.all.total_deg) << filters::FilterMethodName(defaults.init_filter);
}

}  // namespace
}  // namespace mimu::smoother
