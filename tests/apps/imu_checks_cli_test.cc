// The IMU plausibility checks (core/imu_checks.h) through every subcommand that reads an IMU log:
// on a simulated log whose gyro was written in deg/s, each warns on stderr and runs, and with
// --strict each refuses with the finding in its one error line and leaves no output behind.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "core/conventions.h"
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

}  // namespace
}  // namespace mimu
