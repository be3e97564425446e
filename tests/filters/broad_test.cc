// Every 9-axis filter on real data (BROAD; Laidig et al., Data 6(7):72, 2021, CC BY 4.0),
// scored as the dataset defines it (eval/broad_runner: movement phase, as given, no time shift).
// Bounds: in the dataset paper's case study Madgwick's filter averaged 4.96° and Mahony's
// 7.49° total RMSE over all 39 trials at their best common parameters; on an undisturbed
// rotation trial every 9-axis filter here must stay below the worse of the two (7.5°), and on
// the magnetically disturbed trials below 3× that (the paper's filters have no protection
// against a stationary magnet in reach of the sensor). The undisturbed bound is also well above
// real-time VQF's figures on these files (broad/README.md: 1.71° on trial 07) so that it tests
// sanity, not tuning.
#include <gtest/gtest.h>

#include <ostream>
#include <string>

#include "core/io/broad_mat.h"
#include "eval/broad_runner.h"
#include "filters/filter.h"
#include "tests/test_util.h"

namespace mimu::filters {
namespace {

/// The worse of the dataset paper's best-common-parameter averages (Mahony), deg.
constexpr double kUndisturbedBoundDeg = 7.5;
constexpr double kDisturbedBoundDeg = 3.0 * kUndisturbedBoundDeg;

struct BroadCase {
  std::string trial;
  double bound_deg;
};

// Readable test names in ctest's listing (instead of a byte dump of the struct).
void PrintTo(const BroadCase& c, std::ostream* os) { *os << c.trial; }

class BroadTest : public ::testing::TestWithParam<BroadCase> {};

TEST_P(BroadTest, EveryNineAxisFilterIsBelowTheBound) {
  MIMU_SKIP_WITHOUT_BROAD(GetParam().trial);
  const io::BroadTrial trial = io::ReadBroadMat(mimu::testing::BroadTrialPath(GetParam().trial));
  for (const FilterMethod method : NineAxisFilterMethods()) {
    const Trajectory est = RunFilter(DefaultFilterConfig(method), trial.imu);
    const eval::OrientationMetrics m = eval::ScoreBroadTrial(trial, est);
    EXPECT_LT(m.all.total_deg, GetParam().bound_deg)
        << FilterMethodName(method) << " on " << GetParam().trial;
    EXPECT_GT(m.all.samples, trial.imu.size() / 2);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Trials, BroadTest,
    ::testing::Values(BroadCase{"02_undisturbed_slow_rotation_B", kUndisturbedBoundDeg},
                      BroadCase{"07_undisturbed_fast_rotation_B", kUndisturbedBoundDeg},
                      BroadCase{"29_disturbed_stationary_magnet_B", kDisturbedBoundDeg}),
    [](const auto& info) { return info.param.trial.substr(0, 2); });

TEST(BroadTest, IecfSixAxisHeadingOffsetRemovedInclinationIsSane) {
  const std::string stem = "07_undisturbed_fast_rotation_B";
  MIMU_SKIP_WITHOUT_BROAD(stem);
  const io::BroadTrial trial = io::ReadBroadMat(mimu::testing::BroadTrialPath(stem));
  eval::BroadRunOptions options;
  options.score.remove_heading_offset = true;
  const eval::OrientationMetrics m = eval::ScoreBroadTrial(
      trial, RunFilter(DefaultFilterConfig(FilterMethod::kIecf6), trial.imu), options);
  EXPECT_LT(m.all.inclination_deg, kUndisturbedBoundDeg);
}

}  // namespace
}  // namespace mimu::filters
