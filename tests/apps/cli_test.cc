// Integration tests of the `mimu` command: run the built binary on temporary directories.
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

#include "core/conventions.h"
#include "core/io/broad_mat.h"
#include "core/io/csv.h"
#include "core/params_json.h"
#include "core/signal.h"
#include "eval/filter_config.h"
#include "filters/filter.h"
#include "smoother/smoother.h"
#include "tests/apps/run_mimu.h"
#include "tests/test_util.h"

namespace mimu {
namespace {

constexpr double kTol = 1e-6;  // degrees; scores of exact rotations, through 17-digit CSV text
constexpr char kTrial[] = "07_undisturbed_fast_rotation_B";

using testing::CountLines;
using testing::ErrorCase;
using testing::ExpectOneLineErrors;
using testing::MimuBinary;
using testing::ReadText;
using testing::RunMimu;
using testing::RunResult;

nlohmann::json RunJson(const std::string& dir, const std::string& args) {
  const RunResult r = RunMimu(dir, args);
  EXPECT_EQ(r.code, 0) << r.err;
  return nlohmann::json::parse(r.out);
}

/// Reference rotated in the earth frame: q' = delta ⊗ q (gaps stay gaps).
Trajectory RotateEarth(const Trajectory& ref, const Quat& delta) {
  Trajectory out = ref;
  for (int k = 0; k < ref.size(); ++k) {
    if (!ref.q_wxyz.row(k).hasNaN()) out.set_q(k, (delta * ref.q(k)).normalized());
  }
  return out;
}

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = mimu::testing::MakeTempDir("cli"); }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  /// Converts the test trial once into dir_/conv.
  std::string ConvertTrial() {
    const std::string out = dir_ + "/conv";
    const RunResult r = RunMimu(dir_, "convert --input '" + mimu::testing::BroadTrialPath(kTrial) +
                                          "' --out-dir '" + out + "'");
    EXPECT_EQ(r.code, 0) << r.err;
    return out;
  }
  std::string dir_;
};

TEST_F(CliTest, VersionAndHelp) {
  const RunResult v = RunMimu(dir_, "--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_NE(v.out.find("mimu "), std::string::npos);
  for (const char* cmd : {"convert", "score"}) {
    const RunResult h = RunMimu(dir_, std::string(cmd) + " --help");
    EXPECT_EQ(h.code, 0) << cmd;
    EXPECT_NE(h.out.find("--"), std::string::npos) << cmd;
  }
}

TEST_F(CliTest, ParamsListsTheKeysTheReadersTake) {
  // The smoother's defaults as a document: exactly what the params tree writes.
  const RunResult j = RunMimu(dir_, "params smoother --json");
  ASSERT_EQ(j.code, 0) << j.err;
  EXPECT_EQ(nlohmann::json::parse(j.out), io::WriteParams(smoother::SmootherParams()));
  // The listing: one line per key, with its default and range.
  const RunResult t = RunMimu(dir_, "params smoother");
  ASSERT_EQ(t.code, 0) << t.err;
  EXPECT_EQ(CountLines(t.out),
            static_cast<int>(io::DescribeParams(smoother::SmootherParams()).size()));
  EXPECT_NE(t.out.find("magnetometer.disturbance.hysteresis"), std::string::npos);
  EXPECT_NE(t.out.find("in (0, 1]"), std::string::npos);
  // A filter's document reads back into the same config (the broad preset's defaults).
  const RunResult f = RunMimu(dir_, "params dlkf --preset broad --json");
  ASSERT_EQ(f.code, 0) << f.err;
  const filters::FilterConfig broad =
      filters::DefaultFilterConfig(filters::FilterMethod::kDlkf, filters::FilterPreset::kBroad);
  EXPECT_EQ(nlohmann::json::parse(f.out), eval::FilterConfigToJson(broad));
  ExpectOneLineErrors(dir_, {{"params nosuch", "unknown name 'nosuch'"},
                             {"params gda --preset fast", "--preset must be paper or broad"},
                             {"params simulate --scenario Z", "unknown scenario 'Z'"}});
}

TEST_F(CliTest, ConvertEveryBroadTrialMatchesTheReader) {
  const std::string broad = mimu::testing::BroadDir();
  if (!std::filesystem::is_directory(broad)) GTEST_SKIP() << "no BROAD directory " << broad;
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(broad)) {
    if (io::IsMatFile(e.path().string())) files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) GTEST_SKIP() << "no BROAD .mat files in " << broad;
  EXPECT_EQ(files.size(), 14u);
  for (const std::string& mat : files) {
    SCOPED_TRACE(mat);
    const std::string out = dir_ + "/" + std::filesystem::path(mat).stem().string();
    const RunResult r = RunMimu(dir_, "convert --input '" + mat + "' --out-dir '" + out + "'");
    ASSERT_EQ(r.code, 0) << r.err;
    const io::BroadTrial trial = io::ReadBroadMat(mat);
    const ImuLog imu = io::ReadImuCsv(out + "/imu.csv");
    const Trajectory ref = io::ReadTrajectoryCsv(out + "/reference.csv");
    EXPECT_EQ(imu.t, trial.imu.t);
    EXPECT_EQ(imu.gyr, trial.imu.gyr);
    EXPECT_EQ(imu.acc, trial.imu.acc);
    EXPECT_EQ(imu.mag, trial.imu.mag);
    ASSERT_EQ(ref.size(), trial.reference.size());
    EXPECT_EQ(ref.t, trial.reference.t);
    const VecX* movement = ref.extra.Find("movement");
    ASSERT_NE(movement, nullptr);
    EXPECT_EQ(*movement, *trial.reference.extra.Find("movement"));
    for (int k = 0; k < ref.size(); ++k) {
      if (trial.reference.q_wxyz.row(k).hasNaN()) {
        ASSERT_TRUE(ref.q_wxyz.row(k).array().isNaN().all()) << k;
      } else {
        ASSERT_LT((ref.q_wxyz.row(k) - trial.reference.q_wxyz.row(k)).norm(), 1e-15) << k;
      }
    }
  }
}

TEST_F(CliTest, ScoreAgainstItselfIsZero) {
  MIMU_SKIP_WITHOUT_BROAD(kTrial);
  const std::string conv = ConvertTrial();
  const std::string ref = conv + "/reference.csv";
  const nlohmann::json j =
      RunJson(dir_, "score --estimate '" + ref + "' --reference '" + ref + "' --json");
  for (const char* key :
       {"total_rmse_deg", "heading_rmse_deg", "inclination_rmse_deg", "roll_rmse_deg",
        "pitch_rmse_deg", "yaw_rmse_deg", "total_rmse_static_deg", "roll_rmse_dynamic_deg"}) {
    ASSERT_TRUE(j.contains(key)) << key;
    EXPECT_EQ(j[key].get<double>(), 0.0) << key;
  }
  // Samples scored: the movement phase (the trial's movement column, counted independently).
  const Trajectory traj = io::ReadTrajectoryCsv(ref);
  int expected = 0;
  for (int k = 0; k < traj.size(); ++k) {
    expected += (*traj.extra.Find("movement"))[k] == 1.0 && !traj.q_wxyz.row(k).hasNaN();
  }
  EXPECT_EQ(j["samples"].get<int>(), expected);
  EXPECT_GT(expected, 10000);
  // --imu: the gyro log splits static (|ω| < 20°/s) and dynamic samples.
  const ImuLog imu = io::ReadImuCsv(conv + "/imu.csv");
  int expected_static = 0;
  for (int k = 0; k < traj.size(); ++k) {
    expected_static += (*traj.extra.Find("movement"))[k] == 1.0 && !traj.q_wxyz.row(k).hasNaN() &&
                       imu.gyr.row(k).norm() < 20.0 * kDegToRad;
  }
  const nlohmann::json g = RunJson(dir_, "score --estimate '" + ref + "' --reference '" + ref +
                                             "' --imu '" + conv + "/imu.csv' --json");
  EXPECT_EQ(g["samples_static"].get<int>(), expected_static);
  EXPECT_EQ(g["samples_dynamic"].get<int>(), expected - expected_static);
}

TEST_F(CliTest, ScoreOfKnownRotationsGivesThatAngle) {
  MIMU_SKIP_WITHOUT_BROAD(kTrial);
  const std::string conv = ConvertTrial();
  const std::string ref_path = conv + "/reference.csv";
  const Trajectory ref = io::ReadTrajectoryCsv(ref_path);
  const std::string yaw10 = dir_ + "/yaw10.csv";
  const std::string roll5 = dir_ + "/roll5.csv";
  // 10° about earth z: q_err = Rz(10°) -> total = heading = 10°, inclination 0; ZYX yaw +10°.
  io::WriteTrajectoryCsv(yaw10, RotateEarth(ref, QuatFromYaw(10.0 * kDegToRad)));
  // 5° about earth x: q_err = Rx(5°) -> total = inclination = 5°, heading 0.
  io::WriteTrajectoryCsv(roll5,
                         RotateEarth(ref, Quat(Eigen::AngleAxisd(5.0 * kDegToRad, Vec3::UnitX()))));
  const nlohmann::json a =
      RunJson(dir_, "score --estimate '" + yaw10 + "' --reference '" + ref_path + "' --json");
  EXPECT_NEAR(a["total_rmse_deg"].get<double>(), 10.0, kTol);
  EXPECT_NEAR(a["heading_rmse_deg"].get<double>(), 10.0, kTol);
  EXPECT_NEAR(a["inclination_rmse_deg"].get<double>(), 0.0, kTol);
  EXPECT_NEAR(a["yaw_rmse_deg"].get<double>(), 10.0, kTol);
  EXPECT_NEAR(a["roll_rmse_deg"].get<double>(), 0.0, kTol);
  EXPECT_NEAR(a["pitch_rmse_deg"].get<double>(), 0.0, kTol);
  const nlohmann::json b =
      RunJson(dir_, "score --estimate '" + roll5 + "' --reference '" + ref_path + "' --json");
  EXPECT_NEAR(b["total_rmse_deg"].get<double>(), 5.0, kTol);
  EXPECT_NEAR(b["inclination_rmse_deg"].get<double>(), 5.0, kTol);
  EXPECT_NEAR(b["heading_rmse_deg"].get<double>(), 0.0, kTol);
  // Heading offset removal takes out exactly the 10° and reports it.
  const nlohmann::json c = RunJson(dir_, "score --estimate '" + yaw10 + "' --reference '" +
                                             ref_path + "' --remove-heading-offset --json");
  EXPECT_TRUE(c["heading_offset_removed"].get<bool>());
  EXPECT_NEAR(c["heading_offset_deg"].get<double>(), 10.0, kTol);
  EXPECT_NEAR(c["total_rmse_deg"].get<double>(), 0.0, kTol);
  // The text report prints the same figure.
  const RunResult text =
      RunMimu(dir_, "score --estimate '" + yaw10 + "' --reference '" + ref_path + "'");
  EXPECT_EQ(text.code, 0);
  EXPECT_NE(text.out.find("10.00"), std::string::npos) << text.out;
}

TEST_F(CliTest, MaskAllScoresOutsideTheMovementPhase) {
  // Synthetic reference: 100 samples, movement only for k >= 50; the estimate is 20° off in
  // heading for k < 50. --mask movement: 0°. --mask all: sqrt(50 · 20² / 100) = 20/√2°.
  Trajectory ref;
  ref.Resize(100);
  VecX movement(100);
  for (int k = 0; k < 100; ++k) {
    ref.t[k] = 0.01 * k;
    ref.set_q(k, QuatFromEulerZyx(0.1, 0.2, 0.01 * k));
    movement[k] = k >= 50;
  }
  ref.extra.Set("movement", movement);
  Trajectory est = ref;
  est.extra.columns.clear();
  for (int k = 0; k < 50; ++k) est.set_q(k, QuatFromYaw(20.0 * kDegToRad) * ref.q(k));
  io::WriteTrajectoryCsv(dir_ + "/ref.csv", ref);
  io::WriteTrajectoryCsv(dir_ + "/est.csv", est);
  const std::string base =
      "score --estimate '" + dir_ + "/est.csv' --reference '" + dir_ + "/ref.csv' --json";
  EXPECT_NEAR(RunJson(dir_, base)["heading_rmse_deg"].get<double>(), 0.0, kTol);
  EXPECT_NEAR(RunJson(dir_, base + " --mask all")["heading_rmse_deg"].get<double>(),
              20.0 / std::sqrt(2.0), kTol);
}

TEST_F(CliTest, ReferenceIsResampledOntoTheEstimateTimestamps) {
  // Reference rotating about z at 1 rad/s sampled at 100 Hz; estimate at the midpoints
  // t = 0.005 + 0.01 k with yaw(t) + 10°: slerp is exact for constant-rate rotation about a
  // fixed axis, so the heading error is exactly 10°. The last midpoint lies beyond the
  // reference and is not scored.
  Trajectory ref;
  ref.Resize(101);
  for (int k = 0; k <= 100; ++k) {
    ref.t[k] = 0.01 * k;
    ref.set_q(k, QuatFromYaw(ref.t[k]));
  }
  Trajectory est;
  est.Resize(101);
  for (int k = 0; k <= 100; ++k) {
    est.t[k] = 0.005 + 0.01 * k;
    est.set_q(k, QuatFromYaw(est.t[k] + 10.0 * kDegToRad));
  }
  io::WriteTrajectoryCsv(dir_ + "/ref.csv", ref);
  io::WriteTrajectoryCsv(dir_ + "/est.csv", est);
  const nlohmann::json j = RunJson(dir_, "score --estimate '" + dir_ + "/est.csv' --reference '" +
                                             dir_ + "/ref.csv' --mask all --json");
  EXPECT_NEAR(j["heading_rmse_deg"].get<double>(), 10.0, kTol);
  EXPECT_EQ(j["samples"].get<int>(), 100);
  EXPECT_EQ(j["reference_nan_skipped"].get<int>(), 1);
  // 1 rad/s ≈ 57°/s: every sample is dynamic.
  EXPECT_EQ(j["samples_dynamic"].get<int>(), 100);
}

TEST_F(CliTest, ScoreRemovesAKnownTimeOffset) {
  // Real motion: the committed BROAD excerpt's reference. From it, an IMU that lags by 0.63
  // samples (its gyro is the rate of the reference at t − τ) and the estimate a perfect
  // estimator on the IMU's time base would give (the reference at t − τ).
  const std::string ref_path = std::string(MIMU_SOURCE_DIR) + "/data/broad_excerpt/reference.csv";
  const Trajectory ref = io::ReadTrajectoryCsv(ref_path);
  const int n = ref.size();
  const double dt = (ref.t[n - 1] - ref.t[0]) / (n - 1);
  const double tau = 0.63 * dt;
  const VecX earlier = ref.t.array() - tau;
  Trajectory late = ResampleOrientation(ref, earlier);
  late.t = ref.t;
  ImuLog imu;
  imu.t = ref.t;
  imu.gyr = AngularVelocityFromOrientation(late);
  for (int k = 0; k < n; ++k) {
    if (imu.gyr.row(k).hasNaN()) imu.gyr.row(k).setZero();  // at gaps and the first sample
  }
  imu.acc = MatX3::Zero(n, 3);
  imu.acc.col(2).setConstant(kGravity);
  const std::string est_path = dir_ + "/late.csv", imu_path = dir_ + "/late_imu.csv";
  io::WriteTrajectoryCsv(est_path, late);
  io::WriteImuCsv(imu_path, imu);
  const std::string base = "score --estimate '" + est_path + "' --reference '" + ref_path +
                           "' --imu '" + imu_path + "' --json";
  const nlohmann::json as_given = RunJson(dir_, base);
  EXPECT_FALSE(as_given["time_offset_removed"].get<bool>());
  EXPECT_GT(as_given["total_rmse_deg"].get<double>(), 0.05);  // the lag alone, fast rotation
  const nlohmann::json aligned = RunJson(dir_, base + " --remove-time-offset");
  EXPECT_TRUE(aligned["time_offset_removed"].get<bool>());
  EXPECT_NEAR(aligned["time_offset_s"].get<double>(), tau, 0.02 * dt);
  EXPECT_LT(aligned["total_rmse_deg"].get<double>(),
            0.1 * as_given["total_rmse_deg"].get<double>());
  // The text report states the lag it removed, in ms.
  const RunResult text =
      RunMimu(dir_, "score --estimate '" + est_path + "' --reference '" + ref_path + "' --imu '" +
                        imu_path + "' --remove-time-offset");
  EXPECT_EQ(text.code, 0);
  EXPECT_NE(text.out.find("time offset removed: the IMU lags the reference by"), std::string::npos)
      << text.out;
}

TEST_F(CliTest, ErrorsAreOneLineOnStderrWithNonZeroExit) {
  io::WriteFileAtomic(dir_ + "/ok.csv", "t,qw,qx,qy,qz,movement\n0,1,0,0,0,1\n0.01,1,0,0,0,1\n");
  io::WriteFileAtomic(dir_ + "/bad.csv", "t,qw,qx,qy,qz\n0,1,0,0,0\n0.01,1,0,zero,0\n");
  io::WriteFileAtomic(dir_ + "/nomove.csv", "t,qw,qx,qy,qz\n0,1,0,0,0\n0.01,1,0,0,0\n");
  io::WriteFileAtomic(dir_ + "/not.mat", "not a mat file\n");
  io::WriteFileAtomic(dir_ + "/imu1.csv",
                      "t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n0,0,0,0,0,0,9.8\n");
  io::WriteFileAtomic(
      dir_ + "/imu2.csv",
      "t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n0,0,0,0,0,0,9.8\n0.01,0,0,0,0,0,9.8\n");
  const std::vector<ErrorCase> cases = {
      {"score --estimate '" + dir_ + "/missing.csv' --reference '" + dir_ + "/ok.csv'",
       "missing.csv: file does not exist"},
      {"score --estimate '" + dir_ + "/bad.csv' --reference '" + dir_ + "/ok.csv'",
       "bad.csv:3:4: field 'qy' is not a number: 'zero'"},
      {"score --estimate '" + dir_ + "/ok.csv' --reference '" + dir_ +
           "/nomove.csv' --mask movement",
       "nomove.csv: missing required column 'movement'"},
      {"score --estimate '" + dir_ + "/ok.csv' --reference '" + dir_ + "/ok.csv' --mask some",
       "--mask must be 'auto', 'movement' or 'all'"},
      {"score --estimate '" + dir_ + "/ok.csv' --reference '" + dir_ + "/ok.csv' --imu '" + dir_ +
           "/imu1.csv'",
       "--imu must be on the estimate's timestamps"},
      {"score --estimate '" + dir_ + "/ok.csv' --reference '" + dir_ +
           "/ok.csv' --remove-time-offset",
       "--remove-time-offset needs --imu"},
      {"score --estimate '" + dir_ + "/ok.csv' --reference '" + dir_ + "/ok.csv' --imu '" + dir_ +
           "/imu2.csv' --remove-time-offset",
       "no time offset could be estimated"},
      {"convert --input '" + dir_ + "/ok.csv' --out-dir '" + dir_ + "/o'", "BROAD .mat"},
      {"convert --input '" + dir_ + "/not.mat' --out-dir '" + dir_ + "/o'", "not.mat"},
      {"convert --input '" + dir_ + "/absent.mat' --out-dir '" + dir_ + "/o'",
       "absent.mat: file does not exist"},
  };
  ExpectOneLineErrors(dir_, cases);
  // Missing required options are a usage error (CLI11), also non-zero.
  EXPECT_NE(RunMimu(dir_, "score --estimate x.csv").code, 0);
}

TEST_F(CliTest, SmoothWritesTrajectorySummaryAndCovariance) {
  // The committed BROAD excerpt (data/broad_excerpt), so this runs without ../shared.
  const std::string imu = std::string(MIMU_SOURCE_DIR) + "/data/broad_excerpt/imu.csv";
  const std::string out = dir_ + "/traj.csv", sum = dir_ + "/summary.json", cov = dir_ + "/cov.csv";
  const RunResult r = RunMimu(dir_, "smooth --input '" + imu + "' --out '" + out + "' --summary '" +
                                        sum + "' --covariance '" + cov + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("smoothed 7143 samples"), std::string::npos) << r.out;
  const io::CsvTable traj = io::ReadCsv(out);
  EXPECT_EQ(traj.rows(), 7143);
  for (const char* c : {"t", "qw", "qx", "qy", "qz", "mag_disturbed", "acc_disturbed"}) {
    EXPECT_GE(traj.Find(c), 0) << c;
  }
  const nlohmann::json s = nlohmann::json::parse(ReadText(sum));
  EXPECT_TRUE(s["usable"].get<bool>());
  EXPECT_EQ(s["samples"].get<int>(), 7143);
  EXPECT_TRUE(s["params"]["compute_covariance"].get<bool>());
  // One covariance row per knot, at the knot times (every knot_interval samples of the
  // trajectory), symmetric with positive variances.
  const io::CsvTable c = io::ReadCsv(cov);
  const int nk = s["num_knots"].get<int>(), K = s["knot_interval_samples"].get<int>();
  ASSERT_EQ(c.rows(), nk);
  const VecX& t = c.Require("t");
  EXPECT_EQ(t[1], traj.Require("t")[K]);
  for (int i = 0; i < nk; ++i) {
    EXPECT_GT(c.Require("cov_xx")[i], 0.0);
    EXPECT_GT(c.Require("cov_zz")[i], 0.0);
    EXPECT_EQ(c.Require("cov_xz")[i], c.Require("cov_zx")[i]);
  }
  // Errors: one line, non-zero exit, and no output left behind.
  const std::string bad_out = dir_ + "/never.csv";
  io::WriteFileAtomic(dir_ + "/cal.json", R"({"gyr_bias": [0.01, 0, 0]})");
  const std::vector<ErrorCase> cases = {
      {"smooth --input '" + imu + "' --calibration '" + dir_ + "/cal.json' --out '" + bad_out + "'",
       "cal.json: not a calibration"},
      {"smooth --input '" + dir_ + "/absent.csv' --out '" + bad_out + "'",
       "absent.csv: file does not exist"},
      {"smooth --input '" + imu + "' --params '" + dir_ + "/absent.json' --out '" + bad_out + "'",
       "absent.json"},
  };
  ExpectOneLineErrors(dir_, cases);
  EXPECT_FALSE(std::filesystem::exists(bad_out));
}

TEST_F(CliTest, SmoothAppliesTheCalibrationFirst) {
  // A gyro-bias calibration subtracts a constant from every gyro reading, so the smoother's
  // own bias estimate must shift by exactly that constant and the orientation stay put (up to
  // the bias prior's pull toward the initial filter's estimate; measured: 1.7e-5 rad/s and
  // 0.005°).
  const std::string imu = std::string(MIMU_SOURCE_DIR) + "/data/broad_excerpt/imu.csv";
  const Vec3 b(0.01, -0.02, 0.005);
  io::WriteFileAtomic(dir_ + "/cal.json",
                      "{\"gyroscope\": {\"bias_rad_s\": [0.01, -0.02, 0.005]}}");
  ASSERT_EQ(RunMimu(dir_, "smooth --input '" + imu + "' --out '" + dir_ + "/raw.csv'").code, 0);
  ASSERT_EQ(RunMimu(dir_, "smooth --input '" + imu + "' --calibration '" + dir_ +
                              "/cal.json' --out '" + dir_ + "/cal.csv'")
                .code,
            0);
  const Trajectory raw = io::ReadTrajectoryCsv(dir_ + "/raw.csv");
  const Trajectory cal = io::ReadTrajectoryCsv(dir_ + "/cal.csv");
  ASSERT_EQ(raw.size(), cal.size());
  ASSERT_TRUE(raw.has_bias() && cal.has_bias());
  double bias_err = 0.0, angle_deg = 0.0;
  for (int k = 0; k < raw.size(); ++k) {
    const Vec3 shift = (raw.gyr_bias.row(k) - cal.gyr_bias.row(k)).transpose();
    bias_err = std::max(bias_err, (shift - b).cwiseAbs().maxCoeff());
    angle_deg = std::max(angle_deg, AngleBetween(raw.q(k), cal.q(k)) * kRadToDeg);
  }
  EXPECT_LT(bias_err, 1e-4);
  EXPECT_LT(angle_deg, 0.05);
}

TEST_F(CliTest, ConvertSampleRangeKeepsOriginalTimestamps) {
  MIMU_SKIP_WITHOUT_BROAD(kTrial);
  const std::string out = dir_ + "/excerpt";
  const RunResult r =
      RunMimu(dir_, "convert --input '" + mimu::testing::BroadTrialPath(kTrial) + "' --out-dir '" +
                        out + "' --first-sample 1000 --num-samples 500");
  ASSERT_EQ(r.code, 0) << r.err;
  const io::BroadTrial trial = io::ReadBroadMat(mimu::testing::BroadTrialPath(kTrial));
  const ImuLog imu = io::ReadImuCsv(out + "/imu.csv");
  ASSERT_EQ(imu.size(), 500);
  EXPECT_EQ(imu.t[0], trial.imu.t[1000]);
  EXPECT_EQ(imu.gyr.row(499), trial.imu.gyr.row(1499));
  EXPECT_NE(RunMimu(dir_, "convert --input '" + mimu::testing::BroadTrialPath(kTrial) +
                              "' --out-dir '" + out + "' --first-sample 60000")
                .code,
            0);
}

}  // namespace
}  // namespace mimu
