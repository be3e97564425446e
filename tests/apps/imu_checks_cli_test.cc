// The IMU plausibility checks (core/imu_checks.h) through every subcommand that reads an IMU log:
// on a simulated log whose gyro was written in deg/s, each warns on stderr and runs, and with
// --strict each refuses with the finding in its one error line and leaves no output behind.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "core/conventions.h"
#include "core/imu_checks.h"
#include "core/io/csv.h"
#include "tests/apps/run_mimu.h"
#include "tests/test_util.h"

namespace mimu {
namespace {

using testing::RunMimu;
using testing::RunResult;

TEST(ImuChecksCliTest, EverySubcommandWarnsAndRefusesUnderStrict) {
  const std::string dir = mimu::testing::MakeTempDir("imu_checks_cli");
  ASSERT_EQ(RunMimu(dir, "simulate --scenario alignment --seed 1 --out-dir '" + dir + "'").code, 0);
  ImuLog log = io::ReadImuCsv(dir + "/imu.csv");
  log.gyr *= kRadToDeg;
  io::WriteImuCsv(dir + "/deg.csv", log);
  const std::string in = "'" + dir + "/deg.csv'", out = "'" + dir + "/out'";
  const std::string cal = " --calibration '" + dir + "/truth.json'";
  const std::vector<std::string> commands = {
      "smooth --input " + in + " --out " + out,
      "filter --method mahony --input " + in + " --out " + out,
      "calibrate --input " + in + " --out " + out,
      "apply-calibration --input " + in + cal + " --out " + out,
      "align --imu " + in + " --mocap '" + dir + "/mocap.csv'" + cal + " --out " + out,
      "score --estimate '" + dir + "/truth.csv' --reference '" + dir + "/truth.csv' --imu " + in,
  };
  for (const std::string& c : commands) {
    std::filesystem::remove(dir + "/out");
    const RunResult strict = RunMimu(dir, c + " --strict");
    EXPECT_NE(strict.code, 0) << c;
    EXPECT_NE(strict.err.find("deg/s"), std::string::npos) << c << ": " << strict.err;
    EXPECT_NE(strict.err.find("refused under --strict"), std::string::npos) << c;
    EXPECT_EQ(testing::CountLines(strict.err), 1) << c << ": " << strict.err;
    EXPECT_FALSE(std::filesystem::exists(dir + "/out")) << c;
    // Without --strict: a warning, and the command itself decides (here they all run).
    const RunResult lenient = RunMimu(dir, c);
    EXPECT_NE(lenient.err.find("warning: " + dir + "/deg.csv: the gyroscope"), std::string::npos)
        << c << ": " << lenient.err;
  }
  std::filesystem::remove_all(dir);
}

/// The largest absolute difference between two trajectories' quaternions (same length).
double MaxQuatDiff(const Trajectory& a, const Trajectory& b) {
  EXPECT_EQ(a.size(), b.size());
  if (a.size() != b.size()) return 1e9;
  return (a.q_wxyz - b.q_wxyz).cwiseAbs().maxCoeff();
}

// --gaps on the committed excerpt with a 3 s hole cut out of it: warn (default) runs on the log
// as one, refuse stops naming the gap and writes nothing, split estimates each stretch as a log
// of its own: the joined output equals the two stretches estimated separately.
TEST(ImuChecksCliTest, GapsRefuseOrSplit) {
  const std::string dir = mimu::testing::MakeTempDir("gaps_cli");
  const ImuLog full = io::ReadImuCsv(std::string(MIMU_SOURCE_DIR) + "/data/broad_excerpt/imu.csv");
  const int n = full.size(), cut0 = n / 2, cut1 = n / 2 + 3 * 286;  // ≈ 3 s at 285.7 Hz
  const ImuLog a = SliceImuLog(full, 0, cut0), b = SliceImuLog(full, cut1, n);
  ImuLog holed = a;
  holed.t.conservativeResize(a.size() + b.size());
  holed.t.tail(b.size()) = b.t;
  for (MatX3* m : {&holed.gyr, &holed.acc, &holed.mag}) m->conservativeResize(holed.t.size(), 3);
  holed.gyr.bottomRows(b.size()) = b.gyr;
  holed.acc.bottomRows(b.size()) = b.acc;
  holed.mag.bottomRows(b.size()) = b.mag;
  io::WriteImuCsv(dir + "/holed.csv", holed);
  io::WriteImuCsv(dir + "/a.csv", a);
  io::WriteImuCsv(dir + "/b.csv", b);
  ASSERT_EQ(GapSegments(holed).size(), 2u);

  for (const std::string est : {"filter --method iecf", "smooth --threads 1"}) {
    SCOPED_TRACE(est);
    const RunResult refuse = RunMimu(
        dir, est + " --input '" + dir + "/holed.csv' --out '" + dir + "/r.csv' --gaps refuse");
    EXPECT_NE(refuse.code, 0);
    EXPECT_NE(refuse.err.find("timestamp gap"), std::string::npos) << refuse.err;
    EXPECT_NE(refuse.err.find("refused under --gaps refuse"), std::string::npos) << refuse.err;
    EXPECT_FALSE(std::filesystem::exists(dir + "/r.csv"));
    const RunResult warn =
        RunMimu(dir, est + " --input '" + dir + "/holed.csv' --out '" + dir + "/w.csv'");
    ASSERT_EQ(warn.code, 0) << warn.err;
    EXPECT_NE(warn.err.find("warning: " + dir + "/holed.csv: 1 timestamp gap"), std::string::npos)
        << warn.err;
    const RunResult split = RunMimu(
        dir, est + " --input '" + dir + "/holed.csv' --out '" + dir + "/s.csv' --gaps split");
    ASSERT_EQ(split.code, 0) << split.err;
    ASSERT_EQ(RunMimu(dir, est + " --input '" + dir + "/a.csv' --out '" + dir + "/sa.csv'").code,
              0);
    ASSERT_EQ(RunMimu(dir, est + " --input '" + dir + "/b.csv' --out '" + dir + "/sb.csv'").code,
              0);
    const Trajectory s = io::ReadTrajectoryCsv(dir + "/s.csv");
    const Trajectory w = io::ReadTrajectoryCsv(dir + "/w.csv");
    const Trajectory joined = ConcatTrajectories(
        {io::ReadTrajectoryCsv(dir + "/sa.csv"), io::ReadTrajectoryCsv(dir + "/sb.csv")});
    ASSERT_EQ(s.size(), holed.size());
    EXPECT_EQ(MaxQuatDiff(s, joined), 0.0);
    EXPECT_EQ((s.t - holed.t).cwiseAbs().maxCoeff(), 0.0);
    // Estimated as one, the stretch after the gap differs (the gap is integrated over).
    EXPECT_GT(MaxQuatDiff(s, w), 1e-6);
  }
  // The smoother's summary lists the stretches.
  ASSERT_EQ(RunMimu(dir, "smooth --threads 1 --input '" + dir + "/holed.csv' --out '" + dir +
                             "/s2.csv' --summary '" + dir + "/s2.json' --gaps split")
                .code,
            0);
  const std::string summary = testing::ReadText(dir + "/s2.json");
  EXPECT_NE(summary.find("\"segments\""), std::string::npos);
  EXPECT_NE(summary.find("\"first_row\": " + std::to_string(cut0 + 2)), std::string::npos)
      << summary.substr(0, 400);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace mimu
