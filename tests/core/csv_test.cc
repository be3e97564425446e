#include "core/io/csv.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/imu_checks.h"
#include "tests/core/expect_error.h"
#include "tests/test_util.h"

namespace mimu::io {
namespace {

std::string WriteText(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

using mimu::testing::ExpectErrorContains;

constexpr char kImuHeader[] = "t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n";

class CsvTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = mimu::testing::MakeTempDir("csv"); }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string dir_;
};

TEST_F(CsvTest, ReadsColumnsInAnyOrderAndIgnoresExtras) {
  const std::string path = WriteText(dir_, "imu.csv",
                                     "acc_z,t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,temperature\n"
                                     "9.81,0.0,0.1,0.2,0.3,1,2,25.5\n"
                                     "9.80,0.01,-0.1,-0.2,-0.3,-1,-2,25.6\n");
  const ImuLog log = ReadImuCsv(path);
  ASSERT_EQ(log.size(), 2);
  EXPECT_EQ(log.t[1], 0.01);
  EXPECT_EQ(log.gyr(0, 0), 0.1);
  EXPECT_EQ(log.gyr(1, 2), -0.3);
  EXPECT_EQ(log.acc(0, 2), 9.81);
  EXPECT_EQ(log.acc(1, 1), -2.0);
  EXPECT_FALSE(log.has_mag());
  const CsvTable table = ReadCsv(path);
  EXPECT_EQ(table.Find("temperature"), 7);
  EXPECT_EQ(table.columns[7][1], 25.6);
}

TEST_F(CsvTest, AcceptsCrLfSpacesPlusSignAndTrailingNewlines) {
  const std::string path = WriteText(dir_, "imu.csv",
                                     "t, gyr_x ,gyr_y,gyr_z,acc_x,acc_y,acc_z\r\n"
                                     "0, +1e-3 ,2,3,4,5,6\r\n"
                                     "0.5,1,2,3,4,5,6\r\n\r\n\n");
  const ImuLog log = ReadImuCsv(path);
  ASSERT_EQ(log.size(), 2);
  EXPECT_EQ(log.gyr(0, 0), 1e-3);
  EXPECT_EQ(log.t[1], 0.5);
}

TEST_F(CsvTest, NoTrailingNewline) {
  EXPECT_EQ(ReadCsv(WriteText(dir_, "h.csv", "t,qw,qx,qy,qz")).rows(), 0);
  const Trajectory traj =
      ReadTrajectoryCsv(WriteText(dir_, "d.csv", "t,qw,qx,qy,qz\n0,1,0,0,0\n1,0,1,0,0"));
  ASSERT_EQ(traj.size(), 2);
  EXPECT_EQ(traj.q_wxyz(1, 1), 1.0);
}

TEST_F(CsvTest, MissingFile) {
  ExpectErrorContains([&] { ReadImuCsv(dir_ + "/nope.csv"); }, {"nope.csv", "does not exist"});
}

TEST_F(CsvTest, EmptyFile) {
  const std::string path = WriteText(dir_, "empty.csv", "");
  ExpectErrorContains([&] { ReadCsv(path); }, {"empty.csv", "empty"});
}

TEST_F(CsvTest, MissingHeader) {
  const std::string path = WriteText(dir_, "nohdr.csv", "0,1,2,3,4,5,6\n1,1,2,3,4,5,6\n");
  ExpectErrorContains([&] { ReadImuCsv(path); }, {"nohdr.csv:1:1", "missing header"});
  const std::string blank = WriteText(dir_, "blank.csv", "\n0,1\n");
  ExpectErrorContains([&] { ReadCsv(blank); }, {"blank.csv:1", "missing header"});
}

TEST_F(CsvTest, HeaderOnlyIsEmptyForTypedReaders) {
  const std::string path = WriteText(dir_, "hdr.csv", kImuHeader);
  EXPECT_EQ(ReadCsv(path).rows(), 0);
  ExpectErrorContains([&] { ReadImuCsv(path); }, {"hdr.csv", "no data rows"});
}

TEST_F(CsvTest, DuplicateColumn) {
  const std::string path = WriteText(dir_, "dup.csv", "t,gyr_x,t\n0,1,2\n");
  ExpectErrorContains([&] { ReadCsv(path); },
                      {"dup.csv:1:3", "duplicate column name 't'", "column 1"});
}

TEST_F(CsvTest, EmptyColumnName) {
  const std::string path = WriteText(dir_, "emptyname.csv", "t,,x\n0,1,2\n");
  ExpectErrorContains([&] { ReadCsv(path); }, {"emptyname.csv:1:2", "empty column name"});
}

TEST_F(CsvTest, MissingRequiredColumn) {
  const std::string path =
      WriteText(dir_, "nogyr.csv", "t,gyr_x,gyr_y,acc_x,acc_y,acc_z\n0,1,2,3,4,5\n");
  ExpectErrorContains([&] { ReadImuCsv(path); }, {"nogyr.csv", "missing required column 'gyr_z'"});
  const std::string partial_mag = WriteText(
      dir_, "mag.csv", "t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_z\n0,1,2,3,4,5,6,7,8\n");
  ExpectErrorContains([&] { ReadImuCsv(partial_mag); }, {"mag.csv", "'mag_y'"});
  const std::string traj = WriteText(dir_, "traj.csv", "t,qw,qx,qy\n0,1,0,0\n");
  ExpectErrorContains([&] { ReadTrajectoryCsv(traj); },
                      {"traj.csv", "missing required column 'qz'"});
}

TEST_F(CsvTest, WrongFieldCount) {
  const std::string path =
      WriteText(dir_, "count.csv", std::string(kImuHeader) + "0,1,2,3,4,5,6\n0.1,1,2,3,4,5\n");
  ExpectErrorContains([&] { ReadImuCsv(path); },
                      {"count.csv:3", "wrong field count: 6, expected 7"});
  const std::string more =
      WriteText(dir_, "more.csv", std::string(kImuHeader) + "0,1,2,3,4,5,6,7\n");
  ExpectErrorContains([&] { ReadImuCsv(more); }, {"more.csv:2", "wrong field count: 8"});
}

TEST_F(CsvTest, BlankLineInsideData) {
  const std::string path =
      WriteText(dir_, "gap.csv", std::string(kImuHeader) + "0,1,2,3,4,5,6\n\n1,1,2,3,4,5,6\n");
  ExpectErrorContains([&] { ReadImuCsv(path); }, {"gap.csv:3", "blank line"});
}

TEST_F(CsvTest, NonNumericField) {
  const std::string path =
      WriteText(dir_, "text.csv", std::string(kImuHeader) + "0,1,2,3,4,5,6\n0.1,1,2,3,abc,5,6\n");
  ExpectErrorContains([&] { ReadImuCsv(path); },
                      {"text.csv:3:5", "field 'acc_x' is not a number: 'abc'"});
  const std::string partial = WriteText(dir_, "partial.csv", "t,x\n0,1.5x\n");
  ExpectErrorContains([&] { ReadCsv(partial); }, {"partial.csv:2:2", "'1.5x'"});
}

TEST_F(CsvTest, NanOrInfInImuColumns) {
  const std::string nan =
      WriteText(dir_, "nan.csv", std::string(kImuHeader) + "0,1,2,3,4,5,6\n0.1,1,nan,3,4,5,6\n");
  ExpectErrorContains([&] { ReadImuCsv(nan); }, {"nan.csv:3:3", "'gyr_y' is not finite"});
  const std::string empty =
      WriteText(dir_, "emptyfield.csv", std::string(kImuHeader) + "0,1,2,3,4,5,\n");
  ExpectErrorContains([&] { ReadImuCsv(empty); }, {"emptyfield.csv:2:7", "'acc_z' is not finite"});
  const std::string inf = WriteText(dir_, "inf.csv",
                                    "t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n"
                                    "0,1,2,3,4,5,6,7,8,inf\n");
  ExpectErrorContains([&] { ReadImuCsv(inf); }, {"inf.csv:2:10", "'mag_z' is not finite"});
}

TEST_F(CsvTest, NonIncreasingAndDuplicateTimestamps) {
  const std::string dup =
      WriteText(dir_, "dup_t.csv",
                std::string(kImuHeader) + "0,1,2,3,4,5,6\n0.1,1,2,3,4,5,6\n0.1,1,2,3,4,5,6\n");
  ExpectErrorContains([&] { ReadImuCsv(dup); }, {"dup_t.csv:4:1", "duplicates", "line 3"});
  const std::string back =
      WriteText(dir_, "back_t.csv",
                std::string(kImuHeader) + "0,1,2,3,4,5,6\n0.2,1,2,3,4,5,6\n0.1,1,2,3,4,5,6\n");
  ExpectErrorContains([&] { ReadImuCsv(back); }, {"back_t.csv:4:1", "is before"});
  const std::string traj = WriteText(dir_, "traj_t.csv", "t,qw,qx,qy,qz\n1,1,0,0,0\n1,1,0,0,0\n");
  ExpectErrorContains([&] { ReadTrajectoryCsv(traj); }, {"traj_t.csv:3:1", "duplicates"});
  const std::string mocap = WriteText(dir_, "mocap_t.csv", "t,m0_x,m0_y,m0_z\n1,0,0,0\n0,0,0,0\n");
  ExpectErrorContains([&] { ReadMocapCsv(mocap); }, {"mocap_t.csv:3:1", "is before"});
  const std::string nan_t = WriteText(dir_, "nan_t.csv", "t,qw,qx,qy,qz\n,1,0,0,0\n");
  ExpectErrorContains([&] { ReadTrajectoryCsv(nan_t); }, {"nan_t.csv:2:1", "not finite"});
}

TEST_F(CsvTest, TrajectoryQuaternionChecks) {
  const std::string partial = WriteText(dir_, "pq.csv", "t,qw,qx,qy,qz\n0,1,0,0,0\n1,1,,0,0\n");
  ExpectErrorContains([&] { ReadTrajectoryCsv(partial); }, {"pq.csv:3:2", "partly empty"});
  const std::string nonunit = WriteText(dir_, "nu.csv", "t,qw,qx,qy,qz\n0,2,0,0,0\n");
  ExpectErrorContains([&] { ReadTrajectoryCsv(nonunit); }, {"nu.csv:2:2", "not unit (norm 2)"});
  // Six significant digits (norm error ~1e-6) is accepted and normalised.
  const std::string short_digits =
      WriteText(dir_, "sd.csv", "t,qw,qx,qy,qz\n0,0.707107,0.707107,0,0\n1,,,,\n");
  const Trajectory traj = ReadTrajectoryCsv(short_digits);
  EXPECT_NEAR(traj.q_wxyz.row(0).norm(), 1.0, 1e-15);
  EXPECT_TRUE(traj.q_wxyz.row(1).array().isNaN().all());
  traj.Validate("sd.csv");
}

TEST_F(CsvTest, MocapMarkerColumnsMustBeComplete) {
  const std::string hole =
      WriteText(dir_, "hole.csv", "t,m0_x,m0_y,m0_z,m2_x,m2_y,m2_z\n0,1,2,3,4,5,6\n");
  ExpectErrorContains([&] { ReadMocapCsv(hole); }, {"hole.csv", "'m1_x'"});
  // Regression (fuzz_mocap_csv): a lone high marker index made the reader size 3·(k+1) marker
  // columns first (an int overflow, then gigabytes); the missing m0_x is named instead.
  const std::string lone = WriteText(dir_, "lone.csv", "t,m941310544_x\n0,1\n");
  ExpectErrorContains([&] { ReadMocapCsv(lone); }, {"lone.csv", "'m0_x'", "m941310544"});
  // An index beyond int is not a marker column (and no longer undefined behaviour).
  const std::string huge =
      WriteText(dir_, "huge.csv", "t,m0_x,m0_y,m0_z,m99999999999_x\n0,1,2,3,4\n");
  EXPECT_EQ(ReadMocapCsv(huge).num_markers(), 1);
}

TEST_F(CsvTest, ImuRoundTripIsExact) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n01;
  ImuLog log;
  const int n = 500;
  log.t.resize(n);
  log.gyr.resize(n, 3);
  log.acc.resize(n, 3);
  log.mag.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    log.t[i] = 1e3 + i / 285.71428571428572;  // non-representable decimal steps
    for (int k = 0; k < 3; ++k) {
      log.gyr(i, k) = n01(rng) * 1e-7;
      log.acc(i, k) = n01(rng) * 9.81;
      log.mag(i, k) = n01(rng) * 1e5;
    }
  }
  const std::string path = dir_ + "/rt.csv";
  WriteImuCsv(path, log);
  const ImuLog back = ReadImuCsv(path);
  ASSERT_EQ(back.size(), n);
  EXPECT_EQ(back.t, log.t);
  EXPECT_EQ(back.gyr, log.gyr);
  EXPECT_EQ(back.acc, log.acc);
  EXPECT_EQ(back.mag, log.mag);
  // Without magnetometer the columns are not written and not read back.
  log.mag.resize(0, 3);
  WriteImuCsv(path, log);
  EXPECT_FALSE(ReadImuCsv(path).has_mag());
  EXPECT_EQ(ReadCsv(path).names.size(), 7u);
}

TEST_F(CsvTest, TrajectoryRoundTripKeepsBiasGapsAndExtras) {
  Trajectory traj;
  const int n = 50;
  traj.Resize(n);
  traj.gyr_bias.resize(n, 3);
  VecX movement(n), disturbed(n);
  for (int i = 0; i < n; ++i) {
    traj.t[i] = 0.1 * i;
    traj.set_q(i, QuatExp(Vec3(0.01 * i, -0.02 * i, 0.03)).normalized());
    traj.gyr_bias.row(i) << 1e-3 * i, -2e-3, 3e-3;
    movement[i] = i >= 10 ? 1.0 : 0.0;
    disturbed[i] = i % 7 == 0;
  }
  traj.q_wxyz.row(5).setConstant(std::nan(""));
  traj.extra.Set("movement", movement);
  traj.extra.Set("mag_disturbed", disturbed);
  const std::string path = dir_ + "/traj.csv";
  WriteTrajectoryCsv(path, traj);
  const Trajectory back = ReadTrajectoryCsv(path);
  ASSERT_EQ(back.size(), n);
  EXPECT_EQ(back.t, traj.t);
  EXPECT_TRUE(back.q_wxyz.row(5).array().isNaN().all());
  for (int i = 0; i < n; ++i) {
    if (i == 5) continue;
    // Normalisation on read may move the last bit.
    EXPECT_NEAR((back.q_wxyz.row(i) - traj.q_wxyz.row(i)).norm(), 0.0, 1e-15);
  }
  EXPECT_EQ(back.gyr_bias, traj.gyr_bias);
  ASSERT_EQ(back.extra.columns.size(), 2u);
  EXPECT_EQ(back.extra.columns[0].first, "movement");
  EXPECT_EQ(back.extra.columns[1].first, "mag_disturbed");
  EXPECT_EQ(*back.extra.Find("movement"), movement);
  EXPECT_EQ(*back.extra.Find("mag_disturbed"), disturbed);
}

TEST_F(CsvTest, MocapRoundTrip) {
  MocapLog log;
  const int n = 20;
  log.t = VecX::LinSpaced(n, 0.0, 0.19);
  log.q_wxyz.resize(n, 4);
  log.markers.resize(n, 6);
  for (int i = 0; i < n; ++i) {
    const Quat q = QuatExp(Vec3(0.1, 0.2, 0.05 * i));
    log.q_wxyz.row(i) = QuatToWxyz(q).transpose();
    log.markers.row(i) << i, 2 * i, 3 * i, -i, -2 * i, -3 * i;
  }
  log.q_wxyz.row(3).setConstant(std::nan(""));
  log.markers.block(4, 3, 1, 3).setConstant(std::nan(""));
  const std::string path = dir_ + "/mocap.csv";
  WriteMocapCsv(path, log);
  const MocapLog back = ReadMocapCsv(path);
  EXPECT_EQ(back.t, log.t);
  EXPECT_EQ(back.num_markers(), 2);
  EXPECT_TRUE(back.q_wxyz.row(3).array().isNaN().all());
  EXPECT_TRUE(back.markers.block(4, 3, 1, 3).array().isNaN().all());
  EXPECT_EQ(back.markers.block(0, 0, 4, 6), log.markers.block(0, 0, 4, 6));
  EXPECT_NEAR((back.q_wxyz.row(0) - log.q_wxyz.row(0)).norm(), 0.0, 1e-15);
  // Markers only.
  log.q_wxyz.resize(0, 4);
  WriteMocapCsv(path, log);
  EXPECT_FALSE(ReadMocapCsv(path).has_orientation());
}

TEST_F(CsvTest, WriteIsAtomicAndLeavesNoTemporaryFiles) {
  const std::string path = dir_ + "/out.txt";
  WriteFileAtomic(path, "first\n");
  WriteFileAtomic(path, "second\n");
  std::ifstream in(path);
  std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(content, "second\n");
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir_)) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1);
  ExpectErrorContains([&] { WriteFileAtomic(dir_ + "/no/such/dir/x.csv", "x"); },
                      {"x.csv", "temporary file"});
}

/// The names in `dir` (not recursive), sorted.
std::vector<std::string> Entries(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    names.push_back(e.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST_F(CsvTest, WriteRefusesADirectory) {
  std::filesystem::create_directories(dir_ + "/d.csv");
  ExpectErrorContains([&] { WriteFileAtomic(dir_ + "/d.csv", "x"); }, {"d.csv", "directory"});
  EXPECT_EQ(Entries(dir_), std::vector<std::string>{"d.csv"});
}

TEST_F(CsvTest, TransactionPublishesOnlyOnCommit) {
  WriteFileAtomic(dir_ + "/a.txt", "old a\n");
  {
    OutputTransaction outputs;
    WriteFileAtomic(dir_ + "/a.txt", "new a\n");
    WriteFileAtomic(dir_ + "/b.txt", "first b\n");
    WriteFileAtomic(dir_ + "/b.txt", "second b\n");  // replaces the staged first
    CreateOutputDirectories(dir_ + "/sub/deeper");
    WriteFileAtomic(dir_ + "/sub/deeper/c.txt", "c\n");
    // Nothing published yet: the old a.txt is intact, b.txt and c.txt are temporaries.
    EXPECT_EQ(ReadAll(dir_ + "/a.txt"), "old a\n");
    EXPECT_FALSE(std::filesystem::exists(dir_ + "/b.txt"));
    EXPECT_FALSE(std::filesystem::exists(dir_ + "/sub/deeper/c.txt"));
    outputs.Commit();
  }
  EXPECT_EQ(ReadAll(dir_ + "/a.txt"), "new a\n");
  EXPECT_EQ(ReadAll(dir_ + "/b.txt"), "second b\n");
  EXPECT_EQ(ReadAll(dir_ + "/sub/deeper/c.txt"), "c\n");
  EXPECT_EQ(Entries(dir_), (std::vector<std::string>{"a.txt", "b.txt", "sub"}));
  EXPECT_EQ(Entries(dir_ + "/sub/deeper"), std::vector<std::string>{"c.txt"});
}

TEST_F(CsvTest, TransactionWithoutCommitLeavesNothing) {
  WriteFileAtomic(dir_ + "/a.txt", "old a\n");
  std::filesystem::create_directories(dir_ + "/kept");
  try {
    OutputTransaction outputs;
    WriteFileAtomic(dir_ + "/a.txt", "new a\n");
    CreateOutputDirectories(dir_ + "/made/deeper");
    CreateOutputDirectories(dir_ + "/kept");  // existed before: not removed
    WriteFileAtomic(dir_ + "/made/deeper/c.txt", "c\n");
    WriteFileAtomic(dir_ + "/kept/d.txt", "d\n");
    WriteFileAtomic(dir_ + "/no/such/dir/e.txt", "e\n");  // the run fails here
    outputs.Commit();
    ADD_FAILURE() << "the write into a missing directory did not throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("e.txt"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ReadAll(dir_ + "/a.txt"), "old a\n");
  EXPECT_EQ(Entries(dir_), (std::vector<std::string>{"a.txt", "kept"}));
  EXPECT_TRUE(Entries(dir_ + "/kept").empty());
  // Outside a transaction, writes are published at once again.
  WriteFileAtomic(dir_ + "/f.txt", "f\n");
  EXPECT_EQ(ReadAll(dir_ + "/f.txt"), "f\n");
}

TEST_F(CsvTest, LeavingTheTransactionPublishesAndWritesThrough) {
  {
    OutputTransaction outputs;
    WriteFileAtomic(dir_ + "/a.txt", "a\n");
    EXPECT_FALSE(std::filesystem::exists(dir_ + "/a.txt"));
    LeaveOutputTransaction();  // what was staged is published, later writes go straight out
    EXPECT_EQ(ReadAll(dir_ + "/a.txt"), "a\n");
    WriteFileAtomic(dir_ + "/b.txt", "b\n");
    EXPECT_EQ(ReadAll(dir_ + "/b.txt"), "b\n");
    std::filesystem::rename(dir_ + "/b.txt", dir_ + "/c.txt");  // the caller's own rename
    outputs.Commit();                                           // nothing left to do
  }
  EXPECT_EQ(Entries(dir_), (std::vector<std::string>{"a.txt", "c.txt"}));
  // A failing run after leaving keeps what the subcommand published itself.
  {
    OutputTransaction outputs;
    LeaveOutputTransaction();
    WriteFileAtomic(dir_ + "/d.txt", "d\n");
  }
  EXPECT_EQ(ReadAll(dir_ + "/d.txt"), "d\n");
  // The next transaction stages again.
  {
    OutputTransaction outputs;
    WriteFileAtomic(dir_ + "/e.txt", "e\n");
  }
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/e.txt"));
}

TEST_F(CsvTest, ALastLineWithoutNewlineIsTold) {
  // A log cut short inside its last number ("9.80" → "9.8") still parses; only the missing
  // line end tells (core/imu_checks.h CheckImuFile turns it into a finding).
  const std::string whole = std::string(kImuHeader) + "0.0,0,0,0,0,0,9.81\n0.01,0,0,0,0,0,9.80\n";
  const std::string cut_path = WriteText(dir_, "cut.csv", whole.substr(0, whole.size() - 2));
  const std::string whole_path = WriteText(dir_, "whole.csv", whole);
  EXPECT_EQ(ReadImuCsv(cut_path).acc(1, 2), 9.8);  // the premise: it reads as valid
  EXPECT_TRUE(EndsWithoutNewline(cut_path));
  EXPECT_FALSE(EndsWithoutNewline(whole_path));
  const std::vector<std::string> findings = CheckImuFile(ReadImuCsv(cut_path), cut_path);
  ASSERT_EQ(findings.size(), 1u);
  EXPECT_NE(findings[0].find(cut_path + ": the last line (row 2) does not end with a newline"),
            std::string::npos)
      << findings[0];
  EXPECT_TRUE(CheckImuFile(ReadImuCsv(whole_path), whole_path).empty());
  ExpectErrorContains([&] { EndsWithoutNewline(dir_ + "/missing.csv"); },
                      {"missing.csv", "does not exist"});
}

TEST_F(CsvTest, LargeFileRoundTrips) {
  // 360 000 rows ≈ 21 min at BROAD's 285.7 Hz. Read speed on this log is measured by
  // bench/core/io_bench, not here.
  constexpr int kRows = 360000;
  ImuLog log;
  log.t = VecX::LinSpaced(kRows, 0.0, (kRows - 1) / 285.7);
  log.gyr = MatX3::Random(kRows, 3);
  log.acc = MatX3::Random(kRows, 3) * 9.81;
  log.mag = MatX3::Random(kRows, 3) * 50.0;
  const std::string path = dir_ + "/big.csv";
  WriteImuCsv(path, log);
  const ImuLog back = ReadImuCsv(path);
  EXPECT_EQ(back.size(), kRows);
  EXPECT_EQ(back.mag, log.mag);
}

}  // namespace
}  // namespace mimu::io
