// Integration tests of `mimu demo` and `mimu evaluate`: run the built binary on temporary
// directories and check outputs, the printed ratings and the one-line errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/io/csv.h"
#include "tests/apps/run_mimu.h"
#include "tests/test_util.h"

namespace mimu {
namespace {

using testing::ErrorCase;
using testing::ExpectOneLineErrors;
using testing::MimuBinary;
using testing::ReadText;
using testing::RunResult;

/// Runs `mimu <args>` in `dir` (so relative default outputs land there), output captured.
RunResult RunMimu(const std::string& dir, const std::string& args) {
  return testing::RunMimu(dir, args, /*cd_into_dir=*/true);
}

class EvalCliTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = mimu::testing::MakeTempDir("evalcli"); }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string dir_;
};

TEST_F(EvalCliTest, HelpListsTheSubcommands) {
  for (const char* cmd : {"demo", "evaluate", "evaluate broad", "evaluate paper"}) {
    const RunResult h = RunMimu(dir_, std::string(cmd) + " --help");
    EXPECT_EQ(h.code, 0) << cmd;
    EXPECT_NE(h.out.find("--"), std::string::npos) << cmd;
  }
  const RunResult e = RunMimu(dir_, "evaluate --help");
  EXPECT_NE(e.out.find("broad"), std::string::npos);
  EXPECT_NE(e.out.find("paper"), std::string::npos);
}

TEST_F(EvalCliTest, DemoRunsAndWritesItsOutputs) {
  const RunResult r = RunMimu(dir_, "demo --out-dir out --seed 3");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("calibrated with `mimu calibrate`"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("smoother"), std::string::npos);
  const std::string out = dir_ + "/out";
  const nlohmann::json summary = nlohmann::json::parse(ReadText(out + "/summary.json"));
  EXPECT_EQ(summary["simulated"]["scenario"], "E30");
  EXPECT_EQ(summary["simulated"]["seed"], 3);
  const auto& methods = summary["simulated"]["methods"];
  ASSERT_EQ(methods.size(), 7u);  // smoother + 6 filters
  const ImuLog imu = io::ReadImuCsv(out + "/sim/imu.csv");
  for (const auto& m : methods) {
    SCOPED_TRACE(m["method"].get<std::string>());
    const Trajectory traj = io::ReadTrajectoryCsv(m["trajectory"].get<std::string>());
    EXPECT_EQ(traj.size(), imu.size());
    EXPECT_TRUE(m["accuracy"]["yaw_rmse_deg"].is_number());
    EXPECT_TRUE(m["rating"].is_string());
  }
  EXPECT_TRUE(std::filesystem::exists(out + "/sim/truth.csv"));
  EXPECT_TRUE(std::filesystem::exists(out + "/sim/calibration.json"));
  EXPECT_TRUE(std::filesystem::exists(out + "/calibration_routine/imu.csv"));
  // The calibration from the routine is close to the truth (the issue's 0.3 % of 50 µT).
  EXPECT_LT(summary["simulated"]["calibration_hard_iron_error"].get<double>(), 0.15);
  // The committed excerpt is in the source tree, so this part always runs here.
  ASSERT_TRUE(summary["broad_excerpt"].contains("methods")) << summary["broad_excerpt"].dump();
  EXPECT_EQ(summary["broad_excerpt"]["methods"].size(), 7u);
  EXPECT_TRUE(std::filesystem::exists(out + "/broad_excerpt/smoother.csv"));
  EXPECT_LT(summary["total_time_s"].get<double>(), 30.0);
}

TEST_F(EvalCliTest, DemoDefaultOutputDirectory) {
  const RunResult r = RunMimu(dir_, "demo --scenario B");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/mimu_demo_out/summary.json"));
}

TEST_F(EvalCliTest, EvaluatePaperPrintsARating) {
  const RunResult r = RunMimu(
      dir_, "evaluate paper --tests B --methods iecf --seeds 1 --json '" + dir_ + "/p.json'");
  ASSERT_EQ(r.code, 0) << r.err;
  // IECF's roll and pitch are decoupled from the magnetometer (paper Table 5: B Good).
  EXPECT_NE(r.out.find("Good ("), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("roll max deviation"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(ReadText(dir_ + "/p.json"));
  ASSERT_EQ(j["summaries"].size(), 1u);
  EXPECT_EQ(j["summaries"][0]["method"], "iecf");
  EXPECT_EQ(j["summaries"][0]["rating"], "Good");
  EXPECT_EQ(j["results"][0]["seed"], 1);
}

TEST_F(EvalCliTest, EvaluatePaperParamsFileReachesTheFilter) {
  // GDA with a huge β follows the disturbed field in B even in roll/pitch; the protocol keeps
  // rejection off, so the params file must change the figure.
  std::ofstream(dir_ + "/gda.json") << R"({"beta": 2.0})";
  const RunResult base = RunMimu(
      dir_, "evaluate paper --tests B --methods gda --seeds 1 --json '" + dir_ + "/a.json'");
  const RunResult tuned =
      RunMimu(dir_, "evaluate paper --tests B --methods gda --seeds 1 --params-gda '" + dir_ +
                        "/gda.json' --json '" + dir_ + "/b.json'");
  ASSERT_EQ(base.code, 0) << base.err;
  ASSERT_EQ(tuned.code, 0) << tuned.err;
  const auto a = nlohmann::json::parse(ReadText(dir_ + "/a.json"));
  const auto b = nlohmann::json::parse(ReadText(dir_ + "/b.json"));
  EXPECT_NE(a["summaries"][0]["headline_deg"], b["summaries"][0]["headline_deg"]);
}

TEST_F(EvalCliTest, EvaluateBroadOnOneTrial) {
  constexpr char kTrial[] = "07_undisturbed_fast_rotation_B";
  MIMU_SKIP_WITHOUT_BROAD(kTrial);
  const RunResult r =
      RunMimu(dir_, "evaluate broad --dir '" + mimu::testing::BroadDir() +
                        "' --trials 07_ --methods iecf,ekf --json '" + dir_ + "/b.json'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find(kTrial), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("mean"), std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(ReadText(dir_ + "/b.json"));
  ASSERT_EQ(j["runs"].size(), 2u);
  EXPECT_EQ(j["runs"][0]["method"], "iecf");
  EXPECT_EQ(j["runs"][0]["trials"].size(), 1u);
  EXPECT_GT(j["runs"][0]["mean"]["total_rmse_deg"].get<double>(), 0.0);
}

TEST_F(EvalCliTest, EvaluateBroadReferenceQualityOnOneTrial) {
  constexpr char kTrial[] = "07_undisturbed_fast_rotation_B";
  MIMU_SKIP_WITHOUT_BROAD(kTrial);
  const RunResult r = RunMimu(dir_, "evaluate broad --dir '" + mimu::testing::BroadDir() +
                                        "' --trials 07_ --methods iecf,ekf,mahony --reference "
                                        "both --json '" +
                                        dir_ + "/q.json'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("Reference quality"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("against the smoother's estimate"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(ReadText(dir_ + "/q.json"));
  ASSERT_EQ(j["reference_quality"].size(), 1u);
  const nlohmann::json& q = j["reference_quality"][0];
  EXPECT_EQ(q["trial"], kTrial);
  EXPECT_LE(std::abs(q["spearman_rho"].get<double>()), 1.0);
  EXPECT_GT(q["mean_abs_diff_deg"].get<double>(), 0.0);
  EXPECT_TRUE(q["methods"].contains("mahony"));
  // One filter cannot be ranked.
  const RunResult one = RunMimu(dir_, "evaluate broad --dir '" + mimu::testing::BroadDir() +
                                          "' --trials 07_ --methods ekf --reference smoother");
  EXPECT_NE(one.code, 0);
  EXPECT_NE(one.err.find("at least two filters"), std::string::npos) << one.err;
}

TEST_F(EvalCliTest, BadArgumentsAreOneLineErrors) {
  std::ofstream(dir_ + "/bad_key.json") << R"({"no_such_key": 1})";
  std::ofstream(dir_ + "/not_json.json") << "{";
  std::filesystem::create_directories(dir_ + "/empty");
  const std::vector<ErrorCase> cases = {
      {"evaluate paper --tests X", "unknown test 'X'"},
      {"evaluate paper --methods foo", "unknown method 'foo'"},
      {"evaluate paper --seeds 0", "--seeds"},
      {"evaluate paper --seeds abc", "--seeds"},
      {"evaluate paper --methods iecf --params-gda '" + dir_ + "/bad_key.json'",
       "not in --methods"},
      {"evaluate paper --methods iecf --params-iecf '" + dir_ + "/bad_key.json'", "no_such_key"},
      {"evaluate paper --methods iecf --params-iecf '" + dir_ + "/not_json.json'", "not_json"},
      {"evaluate paper --methods iecf --params-iecf '" + dir_ + "/missing.json'", "missing"},
      {"evaluate broad --dir '" + dir_ + "/nowhere'", "not a directory"},
      {"evaluate broad --dir '" + dir_ + "/empty'", "no BROAD .mat files"},
      {"demo --seed -1", "--seed"},
      {"demo --scenario Z --out-dir '" + dir_ + "/d'", "unknown paper test 'Z'"},
  };
  ExpectOneLineErrors(dir_, cases);
  // A missing subcommand is a usage error (CLI11), also non-zero.
  EXPECT_NE(RunMimu(dir_, "evaluate").code, 0);
}

}  // namespace
}  // namespace mimu
