// Issue 17: a failed run leaves nothing behind and never touches its inputs. For every
// subcommand that writes files, a table of failing runs: bad input or bad params (failing
// before any output), and late failures where the last output cannot be written after the
// others were (its path is a directory, or its directory is missing). Each run must exit
// non-zero with its one error line, and afterwards the whole working tree must be exactly as
// before: no output, no temporary file, no directory created, every input byte-identical.
// Successful re-runs are checked to be idempotent (same bytes) and to leave no temporary.
#include <gtest/gtest.h>
#include <matio.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "tests/apps/run_mimu.h"
#include "tests/test_util.h"

namespace mimu {
namespace {

namespace fs = std::filesystem;
using testing::ReadText;
using testing::RunMimu;
using testing::RunResult;

/// Every path under `root` (relative) with its bytes, "<dir>" for a directory.
std::map<std::string, std::string> Snapshot(const std::string& root) {
  std::map<std::string, std::string> s;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    const std::string rel = fs::relative(e.path(), root).string();
    s[rel] = e.is_directory() ? "<dir>" : ReadText(e.path().string());
  }
  return s;
}

/// The entries of `after` that `before` lacks, and those whose bytes changed or went away.
std::string Differences(const std::map<std::string, std::string>& before,
                        const std::map<std::string, std::string>& after) {
  std::string d;
  for (const auto& [p, bytes] : after) {
    const auto it = before.find(p);
    if (it == before.end())
      d += " left behind: " + p + ";";
    else if (it->second != bytes)
      d += " modified: " + p + ";";
  }
  for (const auto& [p, bytes] : before) {
    if (after.count(p) == 0) d += " removed: " + p + ";";
  }
  return d;
}

/// A BROAD-like trial of `n` samples at 100 Hz (the variables ReadBroadMat requires).
void WriteSmallBroadMat(const std::string& path, int n) {
  mat_t* mat = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5);
  ASSERT_NE(mat, nullptr);
  const auto write = [&](const char* name, int cols, double value, int one_col = -1) {
    std::vector<double> v(static_cast<size_t>(n * cols), 0.0);
    for (int r = 0; r < n; ++r) {
      for (int c = 0; c < cols; ++c) v[c * n + r] = (c == one_col) ? 1.0 : value;
    }
    size_t dims[2] = {static_cast<size_t>(n), static_cast<size_t>(cols)};
    matvar_t* var = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, v.data(), 0);
    Mat_VarWrite(mat, var, MAT_COMPRESSION_NONE);
    Mat_VarFree(var);
  };
  write("imu_gyr", 3, 0.01);
  write("imu_acc", 3, 5.66);
  write("imu_mag", 3, 20.0);
  write("opt_quat", 4, 0.0, 0);  // identity [1, 0, 0, 0]
  write("opt_pos", 3, 0.0);
  double rate = 100.0;
  size_t one[2] = {1, 1};
  matvar_t* r = Mat_VarCreate("sampling_rate", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, one, &rate, 0);
  Mat_VarWrite(mat, r, MAT_COMPRESSION_NONE);
  Mat_VarFree(r);
  std::vector<uint8_t> movement(static_cast<size_t>(n), 1);
  size_t dims[2] = {movement.size(), 1};
  matvar_t* m = Mat_VarCreate("movement", MAT_C_UINT8, MAT_T_UINT8, 2, dims, movement.data(), 0);
  Mat_VarWrite(mat, m, MAT_COMPRESSION_NONE);
  Mat_VarFree(m);
  Mat_Close(mat);
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

/// One failing run: `args` (paths under the tree), the substring its error line must hold, and
/// the obstacles (directories) to create first, relative to the tree.
struct FailureCase {
  std::string name;
  std::string args;
  std::string expect;
  std::vector<std::string> obstacle_dirs = {};
};

class NoOutputOnFailureTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new std::string(mimu::testing::MakeTempDir("no_output_tree"));
    logs_ = new std::string(mimu::testing::MakeTempDir("no_output_logs"));
    fs::create_directories(InPath(""));
    // An alignment procedure: imu.csv, mocap.csv, truth.csv, truth.json (a calibration JSON).
    const RunResult r =
        RunMimu(*logs_, "simulate --scenario alignment --seed 2 --duration 20 --out-dir " + In(""));
    ASSERT_EQ(r.code, 0) << r.err;
    // A calibration routine (enough orientations for `mimu calibrate` to succeed).
    const RunResult c =
        RunMimu(*logs_, "simulate --scenario calibration --seed 2 --out-dir " + In("routine"));
    ASSERT_EQ(c.code, 0) << c.err;
    WriteSmallBroadMat(InPath("trial.mat"), 300);
    WriteText(InPath("bad_key.json"), "{\"no_such_key\": 1}\n");
    WriteText(InPath("not_a.mat"), "this is not a MATLAB file\n");
    WriteText(InPath("bad_calibration.json"), "{\"gyroscope\": {\"bias_rad_s\": [1, 2]}}\n");
  }
  static void TearDownTestSuite() {
    fs::remove_all(*root_);
    fs::remove_all(*logs_);
    delete root_;
    delete logs_;
  }
  /// Path of an input file; quoted for a command line; quoted path of an output.
  static std::string InPath(const std::string& f) { return *root_ + "/in/" + f; }
  static std::string In(const std::string& f) { return "'" + InPath(f) + "'"; }
  static std::string Out(const std::string& f) { return "'" + *root_ + "/out/" + f + "'"; }

  /// Runs each case on the tree and checks the exit code, the error and the unchanged tree.
  static void ExpectNothingLeft(const std::vector<FailureCase>& cases) {
    for (const FailureCase& c : cases) {
      SCOPED_TRACE(c.name + ": mimu " + c.args);
      fs::remove_all(*root_ + "/out");
      fs::create_directories(*root_ + "/out");
      for (const std::string& d : c.obstacle_dirs) fs::create_directories(*root_ + "/" + d);
      const auto before = Snapshot(*root_);
      const RunResult r = RunMimu(*logs_, c.args);
      EXPECT_NE(r.code, 0);
      EXPECT_NE(r.err.find("mimu: error: "), std::string::npos) << r.err;
      EXPECT_NE(r.err.find(c.expect), std::string::npos) << r.err;
      EXPECT_EQ(Differences(before, Snapshot(*root_)), "") << r.err;
    }
  }

  static std::string* root_;
  static std::string* logs_;
};
std::string* NoOutputOnFailureTest::root_ = nullptr;
std::string* NoOutputOnFailureTest::logs_ = nullptr;

TEST_F(NoOutputOnFailureTest, ConvertAndSimulate) {
  ExpectNothingLeft({
      {"convert, not a .mat", "convert --input " + In("not_a.mat") + " --out-dir " + Out("c"),
       "not_a.mat"},
      {"convert, slice outside the trial",
       "convert --input " + In("trial.mat") + " --first-sample 400 --out-dir " + Out("c"),
       "outside"},
      // imu.csv is written, then reference.csv cannot be: neither may remain.
      {"convert, late",
       "convert --input " + In("trial.mat") + " --out-dir " + Out("c"),
       "reference.csv",
       {"out/c/reference.csv"}},
      {"simulate, bad params",
       "simulate --scenario A --duration 5 --params " + In("bad_key.json") + " --out-dir " +
           Out("s/deeper"),
       "no_such_key"},
      // imu.csv, mocap.csv and truth.csv are written, then truth.json cannot be.
      {"simulate, late",
       "simulate --scenario A --duration 5 --out-dir " + Out("s"),
       "truth.json",
       {"out/s/truth.json"}},
  });
}

TEST_F(NoOutputOnFailureTest, FilterSmoothCalibrateApply) {
  const std::string imu = In("imu.csv");
  ExpectNothingLeft({
      {"filter, bad params",
       "filter --method mahony --input " + imu + " --params " + In("bad_key.json") + " --out " +
           Out("f.csv"),
       "no_such_key"},
      {"filter, late", "filter --method mahony --input " + imu + " --out " + Out("none/f.csv"),
       "f.csv"},
      {"smooth, bad calibration",
       "smooth --input " + imu + " --calibration " + In("bad_calibration.json") + " --out " +
           Out("s.csv") + " --summary " + Out("s.json"),
       "bad_calibration.json"},
      // The trajectory is written, then the summary cannot be.
      {"smooth, late summary",
       "smooth --input " + imu + " --out " + Out("s.csv") + " --summary " + Out("none/s.json"),
       "s.json"},
      // Trajectory and summary are written, then the covariance cannot be.
      {"smooth, late covariance",
       "smooth --input " + imu + " --out " + Out("s.csv") + " --summary " + Out("s.json") +
           " --covariance " + Out("cov.csv"),
       "cov.csv",
       {"out/cov.csv"}},
      {"calibrate, bad params",
       "calibrate --input " + imu + " --params " + In("bad_key.json") + " --out " + Out("cal.json"),
       "no_such_key"},
      {"calibrate, late",
       "calibrate --input " + In("routine/imu.csv") + " --out " + Out("cal.json"),
       "cal.json",
       {"out/cal.json"}},
      {"apply-calibration, bad calibration",
       "apply-calibration --input " + imu + " --calibration " + In("bad_calibration.json") +
           " --out " + Out("cal.csv"),
       "bad_calibration.json"},
      {"apply-calibration, late",
       "apply-calibration --input " + imu + " --calibration " + In("truth.json") + " --out " +
           Out("none/cal.csv"),
       "cal.csv"},
  });
}

TEST_F(NoOutputOnFailureTest, AlignEvaluateDemo) {
  const std::string align = "align --imu " + In("imu.csv") + " --mocap " + In("mocap.csv") +
                            " --calibration " + In("truth.json");
  ExpectNothingLeft({
      {"align, bad params",
       align + " --params " + In("bad_key.json") + " --out " + Out("a.json") + " --reference " +
           Out("r.csv"),
       "no_such_key"},
      // The reference trajectory is written, then alignment.json cannot be.
      {"align, late", align + " --reference " + Out("r.csv") + " --out " + Out("none/a.json"),
       "a.json"},
      {"evaluate paper, bad params",
       "evaluate paper --tests B --methods gda --seeds 1 --params-gda " + In("bad_key.json") +
           " --json " + Out("e.json"),
       "no_such_key"},
      {"evaluate paper, late",
       "evaluate paper --tests B --methods gda --seeds 1 --json " + Out("e.json"),
       "e.json",
       {"out/e.json"}},
      // Every part of the demo is written, then summary.json, the last output, cannot be.
      {"demo, late",
       "demo --scenario B --out-dir " + Out("d"),
       "summary.json",
       {"out/d/summary.json"}},
  });
}

// Issue 17, solver failures: a Ceres solve stopped by its iteration cap is no result. With the
// cap at one iteration (the solves need several from their starts) the smoother, the
// magnetometer fit and the body/time alignment each stop with their error, naming the
// parameter to raise, and write nothing.
TEST_F(NoOutputOnFailureTest, SolverStoppedByItsCap) {
  WriteText(InPath("smooth_cap.json"), "{\"solver\": {\"max_iterations\": 1}}\n");
  WriteText(InPath("calibrate_cap.json"), "{\"magnetometer\": {\"max_iterations\": 1}}\n");
  WriteText(InPath("align_cap.json"), "{\"body\": {\"max_iterations\": 1}}\n");
  ExpectNothingLeft({
      {"smooth, no convergence",
       "smooth --input " + In("imu.csv") + " --params " + In("smooth_cap.json") + " --out " +
           Out("s.csv") + " --summary " + Out("s.json"),
       "imu.csv: smoother: Ceres did not converge in 1 iterations (raise solver.max_iterations"},
      {"calibrate, no convergence",
       "calibrate --input " + In("routine/imu.csv") + " --mag-fit symmetric --params " +
           In("calibrate_cap.json") + " --out " + Out("cal.json"),
       "routine/imu.csv: magnetometer fit 'symmetric' refused: the refinement did not converge "
       "in 1 iterations (magnetometer.max_iterations)"},
      {"align, no convergence",
       "align --imu " + In("imu.csv") + " --mocap " + In("mocap.csv") + " --calibration " +
           In("truth.json") + " --params " + In("align_cap.json") + " --out " + Out("a.json"),
       "did not converge in 1 iterations (raise body.max_iterations"},
  });
}

// Re-runs give the same bytes and leave no temporary beside them; a run whose output exists
// replaces it (the earlier file is not appended to or kept as a temporary).
TEST_F(NoOutputOnFailureTest, RerunsAreIdempotent) {
  const std::vector<std::string> runs = {
      "simulate --scenario A --duration 5 --seed 4 --out-dir " + Out("s"),
      "convert --input " + In("trial.mat") + " --num-samples 100 --out-dir " + Out("c"),
      "filter --method ekf --input " + In("imu.csv") + " --out " + Out("f.csv"),
      "apply-calibration --input " + In("imu.csv") + " --calibration " + In("truth.json") +
          " --out " + Out("cal.csv"),
  };
  fs::remove_all(*root_ + "/out");
  fs::create_directories(*root_ + "/out");
  for (const std::string& args : runs) {
    SCOPED_TRACE(args);
    const RunResult first = RunMimu(*logs_, args);
    ASSERT_EQ(first.code, 0) << first.err;
    const auto once = Snapshot(*root_);
    const RunResult second = RunMimu(*logs_, args);
    ASSERT_EQ(second.code, 0) << second.err;
    EXPECT_EQ(Differences(once, Snapshot(*root_)), "");
    for (const auto& [path, bytes] : once) {
      EXPECT_EQ(path.find(".tmp."), std::string::npos) << "temporary left: " << path;
    }
  }
}

}  // namespace
}  // namespace mimu
