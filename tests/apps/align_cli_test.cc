// `mimu align` end to end on the simulated alignment procedure (mimu simulate writes imu.csv,
// mocap.csv and truth.json): the alignment.json against the simulator's truth, its reference
// scored by `mimu score` against truth.csv without further options, and the refusals (one
// stderr line, no output file).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "core/conventions.h"
#include "core/io/json_io.h"
#include "tests/apps/run_mimu.h"
#include "tests/test_util.h"

namespace mimu {
namespace {

using testing::RunMimu;
using testing::RunResult;

class AlignCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(mimu::testing::MakeTempDir("align_cli"));
    const RunResult r =
        RunMimu(*dir_, "simulate --scenario alignment --seed 2 --out-dir '" + *dir_ + "'");
    ASSERT_EQ(r.code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete dir_;
  }
  static std::string P(const std::string& f) { return "'" + *dir_ + "/" + f + "'"; }
  static std::string* dir_;
};
std::string* AlignCliTest::dir_ = nullptr;

TEST_F(AlignCliTest, AlignmentMatchesTheTruthAndItsReferenceScores) {
  const RunResult r =
      RunMimu(*dir_, "align --imu " + P("imu.csv") + " --mocap " + P("mocap.csv") +
                         " --calibration " + P("truth.json") + " --estimate-drift --out " +
                         P("al.json") + " --reference " + P("ref.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  const io::Json j = io::ReadJsonFile(*dir_ + "/al.json");
  const Alignment est = io::AlignmentFromJson(j, "al.json");
  const Alignment tru = io::AlignmentFromJson(io::ReadJsonFile(*dir_ + "/truth.json"), "truth");
  // Issue 14's thresholds on the simulated procedure (37 s here, so the drift is loose: 20 ppm,
  // as in tests/calib/alignment_test.cc).
  EXPECT_LT(AngleBetween(est.q_imu_marker, tru.q_imu_marker) * kRadToDeg, 0.1);
  EXPECT_LT(std::abs(est.time_offset_s - tru.time_offset_s), 0.5e-3);
  EXPECT_LT(std::abs(est.clock_drift_ppm - tru.clock_drift_ppm), 20.0);
  EXPECT_LT(AngleBetween(est.q_earth_mocap, tru.q_earth_mocap) * kRadToDeg, 0.3);
  EXPECT_EQ(j["version"], 1);
  EXPECT_GT(j["standard_errors"]["time_offset_s"].get<double>(), 0.0);
  EXPECT_EQ(j["diagnostics"]["orientation_from"], "quaternions");
  EXPECT_TRUE(j["diagnostics"]["body"]["warnings"].empty());
  // The reference on the IMU timestamps is the truth up to the mocap's 0.1° noise.
  const RunResult s = RunMimu(
      *dir_, "score --estimate " + P("ref.csv") + " --reference " + P("truth.csv") + " --json");
  ASSERT_EQ(s.code, 0) << s.err;
  const nlohmann::json m = nlohmann::json::parse(s.out);
  EXPECT_LT(m["total_rmse_deg"].get<double>(), 0.3);
  EXPECT_GT(m["samples"].get<int>(), 3000);
}

TEST_F(AlignCliTest, MarkersGiveTheSameAlignmentAsTheQuaternions) {
  const RunResult r = RunMimu(*dir_, "align --imu " + P("imu.csv") + " --mocap " + P("mocap.csv") +
                                         " --calibration " + P("truth.json") +
                                         " --orientation-from markers --out " + P("alm.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const io::Json j = io::ReadJsonFile(*dir_ + "/alm.json");
  EXPECT_EQ(j["diagnostics"]["orientation_from"], "markers");
  const Alignment est = io::AlignmentFromJson(j, "alm.json");
  const Alignment tru = io::AlignmentFromJson(io::ReadJsonFile(*dir_ + "/truth.json"), "truth");
  // Without drift estimation the offset absorbs the drift at the log's centre (≤ 50 ppm × 20 s =
  // 1 ms), so only the time at the centre is compared: t_mocap(c) = (1 + ε) c + τ.
  const double c = 18.5;
  EXPECT_LT(std::abs(est.ImuToMocapTime(c) - tru.ImuToMocapTime(c)), 0.5e-3);
  EXPECT_LT(AngleBetween(est.q_earth_mocap, tru.q_earth_mocap) * kRadToDeg, 0.3);
}

TEST_F(AlignCliTest, RefusalsWriteNothing) {
  struct Case {
    std::string args, expect;
  };
  const Case cases[] = {
      {"--imu " + P("imu.csv") + " --mocap " + P("mocap.csv") + " --out " + P("mocap.csv"),
       "would overwrite the input"},
      {"--imu " + P("imu.csv") + " --mocap " + P("mocap.csv") + " --world from-trajectory --out " +
           P("x.json"),
       "needs a trajectory"},
      {"--imu " + P("imu.csv") + " --mocap " + P("mocap.csv") + " --time-offset-guess 1000 --out " +
           P("x.json") + " --reference " + P("x.csv"),
       "do not overlap"},
      {"--imu " + P("imu.csv") + " --mocap " + P("tonly.csv") + " --out " + P("x.json"),
       "neither orientation columns"},
  };
  {
    std::FILE* f = std::fopen((*dir_ + "/tonly.csv").c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("t\n0\n0.01\n0.02\n", f);
    std::fclose(f);
  }
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    const RunResult r = RunMimu(*dir_, "align " + c.args);
    EXPECT_NE(r.code, 0);
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << r.err;
    EXPECT_EQ(r.err.rfind("mimu: error: ", 0), 0u) << r.err;
    EXPECT_FALSE(std::filesystem::exists(*dir_ + "/x.json"));
    EXPECT_FALSE(std::filesystem::exists(*dir_ + "/x.csv"));
  }
  EXPECT_TRUE(std::filesystem::exists(*dir_ + "/mocap.csv"));
}

}  // namespace
}  // namespace mimu
