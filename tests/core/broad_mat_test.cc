#include "core/io/broad_mat.h"

#include <gtest/gtest.h>
#include <matio.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/io/csv.h"
#include "tests/test_util.h"

namespace mimu::io {
namespace {

constexpr char kFastRotation[] = "07_undisturbed_fast_rotation_B";
/// BROAD's nominal sampling rate, Hz (dataset README: ≈ 285.7).
constexpr double kBroadRateHz = 285.7;
/// Rest samples: gyro norm below this (rad/s, ≈ 1.7°/s) outside the movement phase.
constexpr double kRestGyrNorm = 0.03;
/// At rest the accelerometer reads |a| = g; 3 % allows for scale errors of a consumer IMU.
constexpr double kAccNormTolerance = 0.03 * kGravity;

std::vector<std::string> BroadFiles() {
  std::vector<std::string> files;
  const std::string dir = mimu::testing::BroadDir();
  if (!std::filesystem::is_directory(dir)) return files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (IsMatFile(e.path().string())) files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

TEST(BroadMatTest, ReadsEveryTrial) {
  const std::vector<std::string> files = BroadFiles();
  if (files.empty()) GTEST_SKIP() << "no BROAD .mat files in " << mimu::testing::BroadDir();
  EXPECT_EQ(files.size(), 14u);
  for (const std::string& path : files) {
    SCOPED_TRACE(path);
    const BroadTrial trial = ReadBroadMat(path);
    const int n = trial.imu.size();
    ASSERT_GT(n, 1000);
    EXPECT_EQ(trial.name, std::filesystem::path(path).stem().string());
    EXPECT_NEAR(trial.sampling_rate_hz, kBroadRateHz, 0.1);
    // t_k = k / rate.
    EXPECT_EQ(trial.imu.t[0], 0.0);
    EXPECT_DOUBLE_EQ(trial.imu.t[n - 1], (n - 1) / trial.sampling_rate_hz);
    EXPECT_TRUE(trial.imu.has_mag());
    EXPECT_EQ(trial.reference.size(), n);
    EXPECT_EQ(trial.reference.t, trial.imu.t);
    EXPECT_EQ(trial.opt_pos.rows(), n);
    const VecX* movement = trial.reference.extra.Find("movement");
    ASSERT_NE(movement, nullptr);
    EXPECT_GT(movement->sum(), 0.0);
    EXPECT_LT(movement->sum(), n);
    double acc_sum = 0.0;
    int rest = 0;
    for (int i = 0; i < n; ++i) {
      if ((*movement)[i] == 0.0 && trial.imu.gyr.row(i).norm() < kRestGyrNorm) {
        acc_sum += trial.imu.acc.row(i).norm();
        ++rest;
      }
    }
    ASSERT_GT(rest, 100);
    EXPECT_NEAR(acc_sum / rest, kGravity, kAccNormTolerance);
    // NaN rows are whole rows, finite rows are unit.
    for (int i = 0; i < n; ++i) {
      const auto row = trial.reference.q_wxyz.row(i);
      if (row.hasNaN()) {
        EXPECT_TRUE(row.array().isNaN().all());
      } else {
        EXPECT_NEAR(row.norm(), 1.0, 1e-12);
      }
    }
  }
}

TEST(BroadMatTest, ReferenceRotatesRestAccelerationToUp) {
  MIMU_SKIP_WITHOUT_BROAD(kFastRotation);
  const BroadTrial trial = ReadBroadMat(mimu::testing::BroadTrialPath(kFastRotation));
  // At rest, the accelerometer reading rotated to the earth frame by the optical reference is
  // +g up (conventions.h: a_S = R_ES^T [0, 0, g]); this checks the [w x y z] order and the
  // direction (IMU to ENU) of opt_quat.
  const VecX& movement = *trial.reference.extra.Find("movement");
  int checked = 0;
  for (int i = 0; i < trial.imu.size(); i += 50) {
    if (trial.reference.q_wxyz.row(i).hasNaN() || movement[i] != 0.0 ||
        trial.imu.gyr.row(i).norm() > kRestGyrNorm) {
      continue;
    }
    const Vec3 acc_earth = trial.reference.q(i) * trial.imu.acc.row(i).transpose();
    EXPECT_NEAR(acc_earth.z(), kGravity, kAccNormTolerance) << "sample " << i;
    EXPECT_LT(acc_earth.head<2>().norm(), 0.5) << "sample " << i;  // < 3° tilt error
    ++checked;
  }
  EXPECT_GT(checked, 10);
  // Same sample count as the file's variables (checked with matio when writing this test).
  EXPECT_EQ(trial.imu.size(), 52518);
}

TEST(BroadMatTest, ReadImuAnyDispatchesOnExtension) {
  MIMU_SKIP_WITHOUT_BROAD(kFastRotation);
  const std::string mat = mimu::testing::BroadTrialPath(kFastRotation);
  const ImuLog from_mat = ReadImuAny(mat);
  const BroadTrial trial = ReadBroadMat(mat);
  EXPECT_EQ(from_mat.t, trial.imu.t);
  EXPECT_EQ(from_mat.gyr, trial.imu.gyr);
  EXPECT_EQ(from_mat.acc, trial.imu.acc);
  EXPECT_EQ(from_mat.mag, trial.imu.mag);
  const std::string dir = mimu::testing::MakeTempDir("broad");
  const std::string csv = dir + "/imu.csv";
  WriteImuCsv(csv, from_mat);
  const ImuLog from_csv = ReadImuAny(csv);
  EXPECT_EQ(from_csv.t, from_mat.t);
  EXPECT_EQ(from_csv.gyr, from_mat.gyr);
  EXPECT_EQ(from_csv.mag, from_mat.mag);
  std::filesystem::remove_all(dir);
}

TEST(BroadMatTest, IsMatFile) {
  EXPECT_TRUE(IsMatFile("a/b/trial.mat"));
  EXPECT_TRUE(IsMatFile("TRIAL.MAT"));
  EXPECT_FALSE(IsMatFile("trial.csv"));
  EXPECT_FALSE(IsMatFile("mat"));
  EXPECT_FALSE(IsMatFile("trial.mat.csv"));
}

TEST(BroadMatTest, BadFilesNameTheFile) {
  const std::string dir = mimu::testing::MakeTempDir("broad_bad");
  try {
    ReadBroadMat(dir + "/missing.mat");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.mat: file does not exist"), std::string::npos)
        << e.what();
  }
  const std::string junk = dir + "/junk.mat";
  std::ofstream(junk) << "this is not a MATLAB file\n";
  try {
    ReadBroadMat(junk);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("junk.mat"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace mimu::io

// ---- Malformed .mat files, written with matio so each defect is known. ----
namespace mimu::io {
namespace {

/// Writes a BROAD-like MAT5 file of n samples at 100 Hz; `mutate` edits the variables first.
struct MatVars {
  int n = 50;
  std::vector<std::pair<std::string, Eigen::MatrixXd>> doubles;
  std::vector<uint8_t> movement;
  bool write_movement = true;
};

MatVars ValidVars(int n) {
  MatVars v;
  v.n = n;
  Eigen::MatrixXd gyr = Eigen::MatrixXd::Zero(n, 3);
  Eigen::MatrixXd acc = Eigen::MatrixXd::Zero(n, 3);
  acc.col(2).setConstant(kGravity);
  Eigen::MatrixXd mag = Eigen::MatrixXd::Zero(n, 3);
  mag.col(1).setConstant(20.0);
  Eigen::MatrixXd quat = Eigen::MatrixXd::Zero(n, 4);
  quat.col(0).setOnes();
  v.doubles = {{"imu_gyr", gyr},
               {"imu_acc", acc},
               {"imu_mag", mag},
               {"opt_quat", quat},
               {"opt_pos", Eigen::MatrixXd::Zero(n, 3)},
               {"sampling_rate", Eigen::MatrixXd::Constant(1, 1, 100.0)}};
  v.movement.assign(static_cast<size_t>(n), 1);
  return v;
}

void WriteMat(const std::string& path, const MatVars& v) {
  mat_t* mat = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5);
  ASSERT_NE(mat, nullptr);
  for (const auto& [name, m] : v.doubles) {
    size_t dims[2] = {static_cast<size_t>(m.rows()), static_cast<size_t>(m.cols())};
    Eigen::MatrixXd copy = m;  // column-major, as MATLAB stores it
    matvar_t* var =
        Mat_VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, copy.data(), 0);
    Mat_VarWrite(mat, var, MAT_COMPRESSION_NONE);
    Mat_VarFree(var);
  }
  if (v.write_movement) {
    size_t dims[2] = {v.movement.size(), 1};
    std::vector<uint8_t> copy = v.movement;
    matvar_t* var = Mat_VarCreate("movement", MAT_C_UINT8, MAT_T_UINT8, 2, dims, copy.data(), 0);
    Mat_VarWrite(mat, var, MAT_COMPRESSION_NONE);
    Mat_VarFree(var);
  }
  Mat_Close(mat);
}

Eigen::MatrixXd* Var(MatVars* v, const std::string& name) {
  for (auto& d : v->doubles) {
    if (d.first == name) return &d.second;
  }
  return nullptr;
}

std::string ErrorOf(const std::string& path) {
  try {
    ReadBroadMat(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

class BroadMatBadTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = mimu::testing::MakeTempDir("broad_mat"); }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string dir_;
};

TEST_F(BroadMatBadTest, ValidSyntheticFileReads) {
  MatVars v = ValidVars(50);
  (*Var(&v, "opt_quat")).row(7).setConstant(std::nan(""));
  v.movement[3] = 0;
  const std::string path = dir_ + "/ok.mat";
  WriteMat(path, v);
  const BroadTrial t = ReadBroadMat(path);
  ASSERT_EQ(t.imu.size(), 50);
  EXPECT_EQ(t.sampling_rate_hz, 100.0);
  EXPECT_EQ(t.imu.t[10], 0.1);  // t_k = k / 100 Hz
  EXPECT_EQ(t.imu.acc(5, 2), kGravity);
  EXPECT_EQ(t.imu.mag(5, 1), 20.0);
  EXPECT_TRUE(t.reference.q_wxyz.row(7).array().isNaN().all());
  EXPECT_EQ((*t.reference.extra.Find("movement"))[3], 0.0);
  EXPECT_EQ(t.reference.extra.Find("movement")->sum(), 49.0);
}

TEST_F(BroadMatBadTest, ImuOnlyReadMatchesTheTrialsImuAndItsChecks) {
  MatVars v = ValidVars(30);
  (*Var(&v, "imu_gyr"))(4, 0) = 0.25;
  const std::string path = dir_ + "/imu.mat";
  WriteMat(path, v);
  const ImuLog imu = ReadBroadImu(path);
  const BroadTrial t = ReadBroadMat(path);
  EXPECT_EQ(imu.t, t.imu.t);
  EXPECT_EQ(imu.gyr, t.imu.gyr);
  EXPECT_EQ(imu.acc, t.imu.acc);
  EXPECT_EQ(imu.mag, t.imu.mag);
  EXPECT_EQ(ReadImuAny(path).gyr, t.imu.gyr);
  // The IMU's defects are found as by ReadBroadMat; the optical reference is not read.
  MatVars bad = ValidVars(20);
  (*Var(&bad, "imu_mag"))(3, 2) = std::nan("");
  WriteMat(dir_ + "/bad_imu.mat", bad);
  try {
    ReadBroadImu(dir_ + "/bad_imu.mat");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'imu_mag' row 4 (sample 3) is not finite"),
              std::string::npos)
        << e.what();
  }
  MatVars bad_ref = ValidVars(20);
  (*Var(&bad_ref, "opt_quat")).row(2).setZero();
  WriteMat(dir_ + "/bad_ref.mat", bad_ref);
  EXPECT_EQ(ReadBroadImu(dir_ + "/bad_ref.mat").size(), 20);
}

TEST_F(BroadMatBadTest, MissingVariable) {
  MatVars v = ValidVars(20);
  v.write_movement = false;
  WriteMat(dir_ + "/a.mat", v);
  const std::string msg = ErrorOf(dir_ + "/a.mat");
  EXPECT_NE(msg.find("a.mat"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'movement' is missing"), std::string::npos) << msg;
}

TEST_F(BroadMatBadTest, WrongShapes) {
  MatVars v = ValidVars(20);
  *Var(&v, "imu_gyr") = Eigen::MatrixXd::Zero(20, 2);
  WriteMat(dir_ + "/b.mat", v);
  const std::string msg = ErrorOf(dir_ + "/b.mat");
  EXPECT_NE(msg.find("'imu_gyr' has shape 20 x 2, expected N x 3"), std::string::npos) << msg;

  MatVars w = ValidVars(20);
  *Var(&w, "opt_quat") = Eigen::MatrixXd::Zero(19, 4);
  WriteMat(dir_ + "/c.mat", w);
  const std::string msg2 = ErrorOf(dir_ + "/c.mat");
  EXPECT_NE(msg2.find("'opt_quat' has shape 19 x 4, expected 20 x 4"), std::string::npos) << msg2;

  MatVars r = ValidVars(20);
  *Var(&r, "sampling_rate") = Eigen::MatrixXd::Constant(1, 2, 100.0);
  WriteMat(dir_ + "/d.mat", r);
  EXPECT_NE(ErrorOf(dir_ + "/d.mat").find("'sampling_rate' has shape 1 x 2"), std::string::npos);
}

TEST_F(BroadMatBadTest, NonFiniteImuAndBadValues) {
  MatVars v = ValidVars(20);
  (*Var(&v, "imu_acc"))(12, 1) = std::numeric_limits<double>::infinity();
  WriteMat(dir_ + "/e.mat", v);
  const std::string msg = ErrorOf(dir_ + "/e.mat");
  EXPECT_NE(msg.find("'imu_acc' row 13 (sample 12) is not finite"), std::string::npos) << msg;

  MatVars m = ValidVars(20);
  m.movement[4] = 2;
  WriteMat(dir_ + "/f.mat", m);
  EXPECT_NE(ErrorOf(dir_ + "/f.mat").find("'movement' row 5 is neither 0 nor 1"),
            std::string::npos);

  MatVars q = ValidVars(20);
  (*Var(&q, "opt_quat")).row(2).setZero();
  WriteMat(dir_ + "/g.mat", q);
  EXPECT_NE(ErrorOf(dir_ + "/g.mat").find("'opt_quat' row 3 is not a unit quaternion"),
            std::string::npos);

  MatVars s = ValidVars(20);
  (*Var(&s, "sampling_rate"))(0, 0) = 0.0;
  WriteMat(dir_ + "/h.mat", s);
  EXPECT_NE(ErrorOf(dir_ + "/h.mat").find("'sampling_rate'"), std::string::npos);
}

// Regression (fuzz_broad_mat): matio takes a file without the MAT 5 header for a MAT v4 file
// and allocated and cleared gigabytes for this 107-byte input; the header is checked first.
TEST_F(BroadMatBadTest, FileWithoutTheMat5HeaderIsRefusedBeforeMatio) {
  const std::string path = dir_ + "/v4_like.mat";
  const unsigned char input[] = {
      0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x0f, 0x4d, 0x41, 0x54, 0x4c, 0x41, 0x42,
      0x20, 0x35, 0x2e, 0x30, 0x20, 0x4d, 0x41, 0x54, 0x2d, 0x66, 0x69, 0x6c, 0x65, 0x2c,
      0x20, 0x50, 0x6c, 0x61, 0x74, 0x66, 0x6f, 0x72, 0x6d, 0x3a, 0x20, 0x78, 0x38, 0x36,
      0x5f, 0x36, 0x34, 0x94, 0x94, 0x94, 0x94, 0x40, 0x94, 0x94, 0x94, 0x94, 0x94, 0x94,
      0x94, 0x94, 0x94, 0x94, 0x94, 0x94, 0x94, 0x94, 0x94, 0x94, 0x94, 0x94, 0x94, 0x94,
      0x94, 0x94, 0x94, 0x94, 0x94, 0x62, 0x94, 0x94, 0x94, 0x94, 0x94, 0x94, 0x94, 0x94,
      0x94, 0x94, 0x94, 0x94, 0x94, 0x94, 0x94, 0x94, 0x94, 0x94, 0x62, 0x6d, 0x94, 0x74,
      0x61, 0x69, 0x6c, 0x69, 0x32, 0x30, 0x32, 0x36, 0x0a,
  };
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(input), sizeof(input));
  const std::string msg = ErrorOf(path);
  EXPECT_NE(msg.find("v4_like.mat: not a MATLAB 5 MAT-file"), std::string::npos) << msg;
  // A MAT 5 header cut short is refused the same way.
  MatVars v = ValidVars(20);
  WriteMat(dir_ + "/full.mat", v);
  std::ifstream in(dir_ + "/full.mat", std::ios::binary);
  std::string head(100, '\0');
  in.read(&head[0], 100);
  std::ofstream(dir_ + "/short.mat", std::ios::binary) << head;
  EXPECT_NE(ErrorOf(dir_ + "/short.mat").find("not a MATLAB 5 MAT-file"), std::string::npos);
}

/// The bytes of an uncompressed MAT 5 file as a v7 file: its header, then each top-level
/// element zlib-compressed in an miCOMPRESSED element (as MATLAB and matio write them).
std::string CompressedCopy(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::string zipped = bytes.substr(0, 128);
  for (size_t off = 128; off + 8 <= bytes.size();) {
    uint32_t n;
    std::memcpy(&n, bytes.data() + off + 4, 4);
    uLongf len = compressBound(8 + n);
    std::string out(len, '\0');
    EXPECT_EQ(compress(reinterpret_cast<Bytef*>(&out[0]), &len,
                       reinterpret_cast<const Bytef*>(bytes.data() + off), 8 + n),
              Z_OK);
    const uint32_t tag[2] = {15, static_cast<uint32_t>(len)};  // miCOMPRESSED, bytes
    zipped.append(reinterpret_cast<const char*>(tag), 8);
    zipped.append(out.data(), len);
    off += 8 + n;
  }
  return zipped;
}

// Regression (fuzz_broad_mat): a variable flagged sparse made matio's sparse reader allocate
// 3 GB for a 2 KB file; sparse arrays are refused before matio reads them.
TEST_F(BroadMatBadTest, SparseVariableIsRefused) {
  MatVars v = ValidVars(12);
  const std::string path = dir_ + "/sparse.mat";
  WriteMat(path, v);  // uncompressed; the first variable is imu_gyr
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  // 128-byte header, the matrix tag (8), the array-flags tag (8): the class byte is byte 144.
  f.seekg(144);
  char array_class = 0;
  f.read(&array_class, 1);
  ASSERT_EQ(array_class, 6);  // mxDOUBLE_CLASS
  f.seekp(144);
  f.put(5);  // mxSPARSE_CLASS
  f.close();
  const std::string msg = ErrorOf(path);
  EXPECT_NE(msg.find("sparse.mat: corrupt MAT-file variable at byte 128: sparse arrays are not "
                     "read"),
            std::string::npos)
      << msg;
}

// A variable whose dimensions claim more data than the file can hold (here 2^31-1 x 2^31-1
// doubles in a file of a few KB) is refused by name before matio allocates for it.
TEST_F(BroadMatBadTest, ForgedDimensionsAreRefused) {
  MatVars v = ValidVars(20);
  const std::string path = dir_ + "/forged.mat";
  WriteMat(path, v);  // uncompressed; the first variable is imu_gyr
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  // 128-byte header, the matrix tag (8), the array-flags element (16), the dimensions tag (8):
  // the two int32 dimensions of imu_gyr start at byte 160.
  f.seekg(152);
  int32_t tag[2];
  f.read(reinterpret_cast<char*>(tag), sizeof(tag));
  ASSERT_EQ(tag[0], 5);  // miINT32
  ASSERT_EQ(tag[1], 8);  // two dimensions
  int32_t dims[2];
  f.read(reinterpret_cast<char*>(dims), sizeof(dims));
  ASSERT_EQ(dims[0], 20);
  ASSERT_EQ(dims[1], 3);
  const int32_t huge[2] = {0x7fffffff, 0x7fffffff};
  f.seekp(160);
  f.write(reinterpret_cast<const char*>(huge), sizeof(huge));
  f.close();
  const std::string msg = ErrorOf(path);
  EXPECT_NE(msg.find("forged.mat: corrupt MAT-file variable at byte 128: its dimensions claim "
                     "more elements than it holds"),
            std::string::npos)
      << msg;

  // The same forged variable zlib-compressed (a v7 file, as BROAD's): matio inflated its tags
  // and allocated what they claim (fuzz_broad_mat found ~3.8 GB); the inflated header is
  // checked first. The file is the header plus one miCOMPRESSED element per variable.
  const std::string zipped = CompressedCopy(path);
  std::ofstream(dir_ + "/forged_zlib.mat", std::ios::binary) << zipped;
  const std::string zmsg = ErrorOf(dir_ + "/forged_zlib.mat");
  EXPECT_NE(zmsg.find("forged_zlib.mat: corrupt MAT-file variable at byte 128: its dimensions "
                      "claim more elements than it holds"),
            std::string::npos)
      << zmsg;
  // Unforged, the compressed file reads (the check passes real compressed variables).
  WriteMat(path, v);
  const std::string good_zipped = CompressedCopy(path);
  std::ofstream(dir_ + "/good_zlib.mat", std::ios::binary) << good_zipped;
  EXPECT_EQ(ReadBroadMat(dir_ + "/good_zlib.mat").imu.size(), 20);
}

}  // namespace
}  // namespace mimu::io
