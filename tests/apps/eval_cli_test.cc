// Integration tests of `mimu demo` and `mimu evaluate`: run the built binary on temporary
// directories and check outputs, the printed ratings and the one-line errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/io/csv.h"
#include "tests/apps/run_mimu.h"
#include "tests/report_check.h"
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

/// Every plot of a report page drew data; returns the ids.
std::vector<std::string> NonEmptyPlots(const std::string& html) {
  std::vector<std::string> ids;
  for (const auto& [id, marks] : testing::PlotMarks(html)) {
    EXPECT_GT(marks, 0) << "plot " << id << " is empty";
    ids.push_back(id);
  }
  return ids;
}

bool Has(const std::vector<std::string>& v, const std::string& x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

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
  // The alignment step: the simulated mocap carried onto the IMU within a degree of the truth.
  EXPECT_TRUE(std::filesystem::exists(out + "/sim/alignment.json"));
  EXPECT_LT(summary["simulated"]["alignment"]["errors"]["reference_rms_deg"].get<double>(), 1.0);
  EXPECT_TRUE(methods[0]["vs_aligned_mocap"]["total_rmse_deg"].is_number());
  // The report, named at the end of the output, with the simulated and the real-data plots.
  EXPECT_NE(r.out.find("Open the report: " + summary["report"].get<std::string>()),
            std::string::npos)
      << r.out;
  const std::vector<std::string> ids = NonEmptyPlots(ReadText(out + "/report.html"));
  for (const char* id : {"paper_headline", "test_E30_field", "test_E30_yaw_error", "broad_total",
                         "broad_excerpt_heading"}) {
    EXPECT_TRUE(Has(ids, id)) << id;
  }
}

TEST_F(EvalCliTest, DemoDefaultOutputDirectory) {
  const RunResult r = RunMimu(dir_, "demo --scenario B");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/mimu_demo_out/summary.json"));
  // B is static: the alignment cannot be determined, and the demo says so instead of failing.
  EXPECT_NE(r.out.find("mocap alignment: not determined by this test"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/mimu_demo_out/sim/alignment.json"));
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
  // Pair determinacy: three filters make three pairs; the discordant ones recounted from the
  // two RMSEs in the same JSON.
  ASSERT_EQ(q["pairs"], 3);
  const char* f[] = {"iecf", "ekf", "mahony"};
  int discordant = 0;
  for (int a = 0; a < 3; ++a) {
    for (int b = a + 1; b < 3; ++b) {
      const nlohmann::json &ma = q["methods"][f[a]], &mb = q["methods"][f[b]];
      const bool optical =
          ma["total_rmse_optical_deg"].get<double>() < mb["total_rmse_optical_deg"].get<double>();
      const bool smoother =
          ma["total_rmse_smoother_deg"].get<double>() < mb["total_rmse_smoother_deg"].get<double>();
      discordant += optical != smoother;
    }
  }
  EXPECT_EQ(q["pairs_discordant"], discordant);
  EXPECT_LE(q["pairs_discordant_ordered_by_trial"].get<int>(), discordant);
  EXPECT_GE(q["pairs_ordered_by_trial"].get<int>(), 0);
  EXPECT_LE(q["pairs_ordered_by_trial"].get<int>(), 3);
  EXPECT_NE(r.out.find("pairs ordered by trial"), std::string::npos) << r.out;
  // One filter cannot be ranked.
  const RunResult one = RunMimu(dir_, "evaluate broad --dir '" + mimu::testing::BroadDir() +
                                          "' --trials 07_ --methods ekf --reference smoother");
  EXPECT_NE(one.code, 0);
  EXPECT_NE(one.err.find("at least two filters"), std::string::npos) << one.err;
}

TEST_F(EvalCliTest, EvaluatePaperOutDirAndJobs) {
  const std::string args =
      "evaluate paper --tests A,B --methods smoother,gda,iecf --seeds 2 --out-dir ";
  const RunResult one = RunMimu(dir_, args + "j1 -j 1");
  const RunResult two = RunMimu(dir_, args + "j2 -j 2 --quiet");
  ASSERT_EQ(one.code, 0) << one.err;
  ASSERT_EQ(two.code, 0) << two.err;
  // Progress per (test, seed) unless --quiet.
  EXPECT_NE(one.err.find("(4/4)"), std::string::npos) << one.err;
  EXPECT_EQ(two.err, "");
  EXPECT_NE(one.out.find("report: j1/report.html"), std::string::npos) << one.out;
  const nlohmann::json a = nlohmann::json::parse(ReadText(dir_ + "/j1/results.json"));
  const nlohmann::json b = nlohmann::json::parse(ReadText(dir_ + "/j2/results.json"));
  EXPECT_EQ(a["kind"], "paper");
  ASSERT_EQ(a["results"].size(), 12u);  // 2 tests x 2 seeds x 3 methods
  // Identical numbers whatever -j (runtimes aside).
  for (size_t i = 0; i < a["results"].size(); ++i) {
    nlohmann::json x = a["results"][i], y = b["results"][i];
    x.erase("runtime_s");
    y.erase("runtime_s");
    EXPECT_EQ(x, y) << i;
  }
  EXPECT_EQ(a["tests"]["B"]["iecf"]["rating"], b["tests"]["B"]["iecf"]["rating"]);
  EXPECT_TRUE(a["tests"]["A"]["gda"].contains("rmse_vs_smoother_deg"));
  ASSERT_EQ(a["reference_quality"].size(), 2u);
  EXPECT_EQ(a["reference_quality"][0]["trial"], "A");
  // CSV: header + one row per run; Markdown: the ratings table.
  const std::string csv = ReadText(dir_ + "/j1/results.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 13);
  EXPECT_NE(ReadText(dir_ + "/j1/results.md").find("| test | smoother | gda | iecf |"),
            std::string::npos);
  const std::string html = ReadText(dir_ + "/j1/report.html");
  const std::vector<std::string> ids = NonEmptyPlots(html);
  for (const char* id : {"paper_headline", "paper_quality", "test_A_field", "test_A_yaw",
                         "test_A_yaw_error", "test_A_tilt_error", "test_B_field"}) {
    EXPECT_TRUE(Has(ids, id)) << id;
  }
  EXPECT_NE(html.find("Test A (seed 1)"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
}

TEST_F(EvalCliTest, ReportOfOneSmoothedLog) {
  const std::string imu = std::string(MIMU_SOURCE_DIR) + "/data/broad_excerpt/imu.csv";
  const RunResult s =
      RunMimu(dir_, "smooth --input '" + imu + "' --out s.csv --summary s.json --covariance c.csv");
  ASSERT_EQ(s.code, 0) << s.err;
  const RunResult r = RunMimu(dir_, "report --trajectory s.csv --imu '" + imu +
                                        "' --summary s.json --covariance c.csv --out r.html");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string html = ReadText(dir_ + "/r.html");
  const std::vector<std::string> ids = NonEmptyPlots(html);
  for (const char* id : {"euler", "sigma", "gyro_bias", "field", "flags"}) {
    EXPECT_TRUE(Has(ids, id)) << id;
  }
  EXPECT_NE(html.find("field_magnitude"), std::string::npos);  // the summary's table
  // A trajectory of another log: refused, naming the file, nothing written.
  std::ofstream(dir_ + "/short.csv") << "t,qw,qx,qy,qz\n0,1,0,0,0\n0.1,1,0,0,0\n";
  const RunResult bad =
      RunMimu(dir_, "report --trajectory short.csv --imu '" + imu + "' --out bad.html");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.err.find("short.csv"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("not on the IMU log's timestamps"), std::string::npos) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/bad.html"));
}

TEST_F(EvalCliTest, EvaluateBroadOutDirAgreesWithScoreByHand) {
  constexpr char kTrial[] = "07_undisturbed_fast_rotation_B";
  MIMU_SKIP_WITHOUT_BROAD(kTrial);
  const std::string mat = mimu::testing::BroadTrialPath(kTrial);
  const RunResult r = RunMimu(dir_, "evaluate broad --dir '" + mimu::testing::BroadDir() +
                                        "' --trials 07_ --methods smoother,iecf,ekf --reference "
                                        "both --aligned --quiet --out-dir out");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(ReadText(dir_ + "/out/results.json"));
  EXPECT_EQ(j["kind"], "broad");
  const nlohmann::json& t = j["trials"][kTrial];
  for (const char* m : {"smoother", "iecf", "ekf"}) {
    ASSERT_TRUE(t.contains(m)) << m;
    EXPECT_TRUE(t[m].contains("total_rmse_deg"));
    EXPECT_TRUE(t[m].contains("runtime_s"));
  }
  EXPECT_TRUE(t["iecf"].contains("vs_smoother"));
  EXPECT_TRUE(t["iecf"].contains("vs_aligned_optical"));
  // Groups from the dataset's trials.json: 07 is in "fast" and "rotation".
  EXPECT_EQ(j["groups"]["fast"]["iecf"]["trials"], 1);
  EXPECT_DOUBLE_EQ(j["groups"]["rotation"]["iecf"]["total_rmse_deg"].get<double>(),
                   t["iecf"]["total_rmse_deg"].get<double>());
  ASSERT_EQ(j["reference_quality_aligned"].size(), 1u);
  // The same figure by hand: convert, filter, score.
  ASSERT_EQ(RunMimu(dir_, "convert --input '" + mat + "' --out-dir trial").code, 0);
  ASSERT_EQ(RunMimu(dir_, "filter --method iecf --input trial/imu.csv --out iecf.csv").code, 0);
  const RunResult sc = RunMimu(
      dir_, "score --estimate iecf.csv --reference trial/reference.csv --imu trial/imu.csv --json");
  ASSERT_EQ(sc.code, 0) << sc.err;
  const nlohmann::json by_hand = nlohmann::json::parse(sc.out);
  EXPECT_NEAR(by_hand["total_rmse_deg"].get<double>(), t["iecf"]["total_rmse_deg"].get<double>(),
              1e-6);
  const std::vector<std::string> ids = NonEmptyPlots(ReadText(dir_ + "/out/report.html"));
  for (const char* id :
       {"broad_total", "quality_as_given", "quality_aligned",
        "07_undisturbed_fast_rotation_B_field", "07_undisturbed_fast_rotation_B_heading"}) {
    EXPECT_TRUE(Has(ids, id)) << id;
  }
  EXPECT_NE(ReadText(dir_ + "/out/results.csv").find(std::string(kTrial) + ",iecf,smoother,"),
            std::string::npos);
  // The group table: 07 alone in "fast", its figure the trial's own.
  char row[96];
  std::snprintf(row, sizeof(row), "| fast | 1 | %.2f |",
                t["smoother"]["total_rmse_deg"].get<double>());
  EXPECT_NE(ReadText(dir_ + "/out/results.md").find(row), std::string::npos) << row;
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
