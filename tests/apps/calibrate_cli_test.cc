// `mimu calibrate` and `mimu apply-calibration` end to end: on a simulated calibration log
// against the simulator's truth, and every refusal (one stderr line naming what is missing, no
// output file). The refusal logs are made here from known motions: m = D Rᵀ h + b.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "core/conventions.h"
#include "core/io/csv.h"
#include "core/io/json_io.h"
#include "tests/apps/run_mimu.h"
#include "tests/test_util.h"

namespace mimu {
namespace {

using testing::RunMimu;
using testing::RunResult;

constexpr double kRateHz = 100.0;
const Vec3 kFieldEnu = Vec3(0.0, 25.0, -43.3);  // 50 µT, dip 60°
const Vec3 kHardIron = Vec3(6.0, -4.0, 3.0);

/// Raw log of the orientation R_ES(t) over `duration_s`: gyro from consecutive orientations,
/// accelerometer at rest (+g up), magnetometer D Rᵀ h + b, no noise.
ImuLog Synthetic(const std::function<Mat3(double)>& R_ES, double duration_s,
                 const Mat3& D = Mat3::Identity()) {
  const int n = static_cast<int>(duration_s * kRateHz);
  ImuLog log;
  log.t.resize(n);
  log.gyr.resize(n, 3);
  log.acc.resize(n, 3);
  log.mag.resize(n, 3);
  const double dt = 1.0 / kRateHz;
  for (int k = 0; k < n; ++k) {
    const double t = k * dt;
    const Mat3 R = R_ES(t);
    log.t[k] = t;
    log.gyr.row(k) = (So3Log(R_ES(t - dt).transpose() * R) / dt).transpose();
    log.acc.row(k) = (R.transpose() * Vec3(0, 0, kGravity)).transpose();
    log.mag.row(k) = (D * R.transpose() * kFieldEnu + kHardIron).transpose();
  }
  return log;
}

Mat3 Rz(double a) { return So3Exp(Vec3(0, 0, a)); }
Mat3 Rx(double a) { return So3Exp(Vec3(a, 0, 0)); }

class CalibrateCliTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = mimu::testing::MakeTempDir("calib_cli"); }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  /// Runs `calibrate` on `imu` with `extra` options into dir_/out.json and expects a refusal
  /// with one stderr line containing `expect` and no output file.
  void ExpectRefusal(const std::string& imu, const std::string& extra, const std::string& expect) {
    SCOPED_TRACE(extra + " -> " + expect);
    const std::string out = dir_ + "/out.json";
    const RunResult r =
        RunMimu(dir_, "calibrate --input '" + imu + "' --out '" + out + "' " + extra);
    EXPECT_NE(r.code, 0);
    EXPECT_EQ(testing::CountLines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(expect), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(out));
  }
  std::string dir_;
};

TEST_F(CalibrateCliTest, CalibrateAndApplyOnASimulatedLog) {
  const std::string sim = dir_ + "/sim";
  ASSERT_EQ(RunMimu(dir_, "simulate --scenario calibration --seed 4 --out-dir '" + sim + "'").code,
            0);
  const std::string calib = dir_ + "/calib.json", cal = dir_ + "/cal.csv";
  const RunResult r =
      RunMimu(dir_, "calibrate --input '" + sim + "/imu.csv' --out '" + calib + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("magnetometer (full)"), std::string::npos) << r.out;
  const io::Json j = io::ReadJsonFile(calib);
  EXPECT_EQ(j.at("version"), 1);
  for (const char* k :
       {"hard_iron", "soft_iron", "rotation_to_imu_wxyz", "field_magnitude", "dip_deg"}) {
    EXPECT_TRUE(j.at("magnetometer").contains(k)) << k;
  }
  EXPECT_TRUE(j.at("gyroscope").contains("bias_rad_s"));
  EXPECT_FALSE(j.at("gyroscope").contains("scale"));  // not estimated
  const io::Json& d = j.at("diagnostics").at("magnetometer");
  EXPECT_LT(d.at("norm_spread_after").get<double>(), 0.005);
  EXPECT_GT(d.at("norm_spread_before").get<double>(), 0.02);  // 5 µT hard iron on 50 µT
  // The true dip of the simulated field (sim/magnetic.h default 60°), within the issue's 0.2°.
  const io::Json truth = io::ReadJsonFile(sim + "/truth.json");
  EXPECT_NEAR(j.at("magnetometer").at("dip_deg").get<double>(),
              truth.at("magnetometer").at("dip_deg").get<double>(), 0.2);

  ASSERT_EQ(RunMimu(dir_, "apply-calibration --input '" + sim + "/imu.csv' --calibration '" +
                              calib + "' --out '" + cal + "'")
                .code,
            0);
  const ImuLog out = io::ReadImuCsv(cal);
  const Trajectory tr = io::ReadTrajectoryCsv(sim + "/truth.csv");
  ASSERT_EQ(out.size(), tr.size());
  const VecX& hx = *tr.extra.Find("mag_true_x");
  const VecX& hy = *tr.extra.Find("mag_true_y");
  const VecX& hz = *tr.extra.Find("mag_true_z");
  double ss = 0.0;
  for (int i = 0; i < out.size(); ++i) {
    const Vec3 m = out.mag.row(i).transpose(), h(hx[i], hy[i], hz[i]);
    ss += std::pow(std::atan2(m.cross(h).norm(), m.dot(h)), 2);
  }
  // The issue's 0.3° for the calibration, in quadrature with the noise floor of the readings
  // themselves (0.2 µT per axis on 50 µT: 0.32° rms): 0.44°.
  EXPECT_LT(std::sqrt(ss / out.size()) * kRadToDeg, std::hypot(0.3, 0.32));
}

TEST_F(CalibrateCliTest, AnOutputNeverReplacesItsInput) {
  const std::string sim = dir_ + "/sim";
  ASSERT_EQ(RunMimu(dir_, "simulate --scenario calibration --seed 1 --out-dir '" + sim + "'").code,
            0);
  const std::string imu = sim + "/imu.csv", truth = sim + "/truth.json";
  const std::string before = testing::ReadText(imu);
  testing::ExpectOneLineErrors(
      dir_,
      {{"calibrate --input '" + imu + "' --out '" + imu + "'", "would overwrite the input"},
       {"apply-calibration --input '" + imu + "' --calibration '" + truth + "' --out '" + imu + "'",
        "would overwrite the input"},
       {"apply-calibration --input '" + imu + "' --calibration '" + truth + "' --out '" + truth +
            "'",
        "would overwrite the input"}});
  EXPECT_EQ(testing::ReadText(imu), before);  // byte for byte
}

TEST_F(CalibrateCliTest, RefusalsNameWhatIsMissingAndWriteNothing) {
  // The lambdas return Mat3, not Eigen's product expression: that would refer to the
  // temporaries Rz(t), Rx(t) after they are gone (ASan: stack-use-after-scope).
  // Rotation about the vertical only, 20 s, never at rest.
  const std::string spin = dir_ + "/spin.csv";
  io::WriteImuCsv(spin, Synthetic([](double t) -> Mat3 { return Rz(t); }, 20.0));
  ExpectRefusal(spin, "", "gyroscope bias refused: no static interval");
  ExpectRefusal(spin, "--no-gyro", "rotation about one axis only");
  // Yaw all round with ±10° of roll: two axes, but the field directions stay near one cone.
  const std::string cone = dir_ + "/cone.csv";
  io::WriteImuCsv(
      cone, Synthetic([](double t) -> Mat3 { return Rz(t) * Rx(0.17 * std::sin(0.7 * t)); }, 30.0));
  ExpectRefusal(cone, "--no-gyro --mag-fit symmetric", "direction coverage");
  // Tumbling about all axes, but always moving fast: nothing still for the rotation and dip.
  const std::string tumble = dir_ + "/tumble.csv";
  io::WriteImuCsv(
      tumble,
      Synthetic([](double t) -> Mat3 { return Rz(1.1 * t) * Rx(1.3 * t) * Rz(0.7 * t); }, 40.0));
  ExpectRefusal(tumble, "--no-gyro --mag-fit full", "too few still or slow samples");
  // The same motion with a soft iron of condition 1.5 against an allowed 1.2.
  const std::string iron = dir_ + "/iron.csv";
  io::WriteImuCsv(
      iron, Synthetic([](double t) -> Mat3 { return Rz(1.1 * t) * Rx(1.3 * t) * Rz(0.7 * t); },
                      40.0, Vec3(1.2, 1.0, 0.8).asDiagonal()));
  io::WriteFileAtomic(dir_ + "/strict.json", R"({"magnetometer": {"max_condition": 1.2}})");
  ExpectRefusal(iron, "--no-gyro --mag-fit symmetric --params '" + dir_ + "/strict.json'",
                "near-singular");
  // Too few samples: 1.5 s.
  const std::string shortlog = dir_ + "/short.csv";
  io::WriteImuCsv(shortlog, Synthetic([](double t) -> Mat3 { return Rz(t) * Rx(t); }, 1.5));
  ExpectRefusal(shortlog, "--no-gyro", "too few samples (150 finite readings, 200 needed)");
  // An unknown params key is an error naming it (strict reading).
  io::WriteFileAtomic(dir_ + "/bad.json", R"({"magnetometer": {"max_conditon": 1.2}})");
  ExpectRefusal(iron, "--no-gyro --params '" + dir_ + "/bad.json'", "max_conditon");
  // With the default params the same soft iron is accepted and recovered.
  const std::string out = dir_ + "/iron.json";
  const RunResult ok = RunMimu(
      dir_, "calibrate --no-gyro --mag-fit symmetric --input '" + iron + "' --out '" + out + "'");
  ASSERT_EQ(ok.code, 0) << ok.err;
  Vec3 b;
  io::JsonGet(io::ReadJsonFile(out).at("magnetometer"), "hard_iron", &b, out);
  EXPECT_LT((b - kHardIron).norm(), 1e-4);
}

}  // namespace
}  // namespace mimu
