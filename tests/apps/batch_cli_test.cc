// `mimu batch`: runs over logs cut from the committed BROAD excerpt (data/broad_excerpt), each
// output checked against the subcommand run directly on the same log; resumability, a failing
// log among good ones, -j 1 against -j 2, and the same job list through GNU parallel.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/io/csv.h"
#include "tests/apps/run_mimu.h"
#include "tests/test_util.h"

extern char** environ;

namespace mimu {
namespace {

namespace fs = std::filesystem;
using testing::ErrorCase;
using testing::ExpectOneLineErrors;
using testing::MimuBinary;
using testing::ReadText;
using testing::RunMimu;
using testing::RunResult;

/// The logs of the test input directory (stem = path below it without .csv) and their start
/// and end times in the excerpt, s: three short logs keep each smoother run well under a second.
struct Piece {
  std::string stem;
  double t0, t1;
};
const std::vector<Piece> kPieces = {
    {"a_first", 0.0, 7.0}, {"b_second", 7.0, 14.0}, {"sub/c_third", 14.0, 21.0}};

/// The wall-time keys of smooth's summary.json: a record of the run, not of the result.
const std::vector<std::string> kSummaryTimeKeys = {"solve_time_s", "total_time_s", "stage_times"};

/// Every file below `root`, relative, sorted.
std::vector<std::string> FilesBelow(const std::string& root) {
  std::vector<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.is_regular_file()) files.push_back(fs::relative(e.path(), root).string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

/// Expects two batch output trees to hold the same files with the same bytes, except job.log
/// (the child's console output, with timings) and the wall-time keys of summary.json.
void ExpectSameOutputs(const std::string& a, const std::string& b) {
  std::vector<std::string> fa = FilesBelow(a), fb = FilesBelow(b);
  ASSERT_EQ(fa, fb) << a << " vs " << b;
  int compared = 0;
  for (const std::string& f : fa) {
    SCOPED_TRACE(f);
    if (fs::path(f).filename() == "job.log") continue;
    if (fs::path(f).filename() == "summary.json") {
      nlohmann::json ja = nlohmann::json::parse(ReadText(a + "/" + f));
      nlohmann::json jb = nlohmann::json::parse(ReadText(b + "/" + f));
      for (const std::string& k : kSummaryTimeKeys) {
        EXPECT_TRUE(ja.contains(k)) << k;
        ja.erase(k);
        jb.erase(k);
      }
      EXPECT_EQ(ja, jb);
    } else {
      EXPECT_EQ(ReadText(a + "/" + f), ReadText(b + "/" + f));
    }
    ++compared;
  }
  EXPECT_GT(compared, 0);
}

class BatchCliTest : public ::testing::Test {
 protected:
  /// Writes the input logs once.
  static void SetUpTestSuite() {
    dir_ = new std::string(mimu::testing::MakeTempDir("batch_cli"));
    const ImuLog log = io::ReadImuCsv(std::string(MIMU_SOURCE_DIR) + "/data/broad_excerpt/imu.csv");
    for (const Piece& p : kPieces) {
      std::vector<int> rows;
      for (int k = 0; k < log.size(); ++k) {
        if (log.t[k] - log.t[0] >= p.t0 && log.t[k] - log.t[0] < p.t1) rows.push_back(k);
      }
      ImuLog part;
      part.t = log.t(rows);
      part.gyr = log.gyr(rows, Eigen::all);
      part.acc = log.acc(rows, Eigen::all);
      part.mag = log.mag(rows, Eigen::all);
      fs::create_directories(fs::path(Input(p.stem)).parent_path());
      io::WriteImuCsv(Input(p.stem), part);
    }
    // A CSV that is not an IMU log: --input-dir leaves it out.
    std::ofstream(*dir_ + "/in/notes.csv") << "t,qw,qx,qy,qz\n0,1,0,0,0\n";
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete first_;
    first_ = nullptr;
  }
  /// The -j 1 run over --input-dir into out1 that the other runs are compared with, made on
  /// first use (ctest runs each test in its own process).
  static const RunResult& First() {
    if (!first_) {
      first_ = new RunResult(RunMimu(*dir_, "batch --input-dir '" + *dir_ + "/in' --out-dir '" +
                                                *dir_ + "/out1' -j 1 smooth"));
    }
    return *first_;
  }
  static std::string Input(const std::string& stem) { return *dir_ + "/in/" + stem + ".csv"; }
  /// A job list naming the three logs with their --input-dir stems (absolute paths).
  static std::string WriteJobList(const std::string& name, const std::string& extra = "") {
    const std::string path = *dir_ + "/" + name;
    std::ofstream f(path);
    f << "# the excerpt's three pieces\n";
    for (const Piece& p : kPieces) f << Input(p.stem) << "\t" << p.stem << "\n";
    f << extra;
    return path;
  }

  static std::string* dir_;
  static RunResult* first_;
};
std::string* BatchCliTest::dir_ = nullptr;
RunResult* BatchCliTest::first_ = nullptr;

TEST_F(BatchCliTest, EachLogEqualsTheSubcommandRunDirectly) {
  ASSERT_EQ(First().code, 0) << First().out << First().err;
  for (const Piece& p : kPieces) {
    SCOPED_TRACE(p.stem);
    const std::string out = *dir_ + "/out1/" + p.stem;
    const std::string ref = *dir_ + "/direct_" + fs::path(p.stem).filename().string() + ".csv";
    const RunResult r =
        RunMimu(*dir_, "smooth --input '" + Input(p.stem) + "' --threads 1 --out '" + ref + "'");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(ReadText(out + "/smoothed.csv"), ReadText(ref));
    const nlohmann::json summary = nlohmann::json::parse(ReadText(out + "/summary.json"));
    EXPECT_EQ(summary["input"], Input(p.stem));
    EXPECT_EQ(summary["params"]["solver"]["num_threads"], 1);
    const nlohmann::json manifest = nlohmann::json::parse(ReadText(out + "/batch.json"));
    EXPECT_EQ(manifest["files"], nlohmann::json({"smoothed.csv", "summary.json"}));
    EXPECT_EQ(manifest["command"], nlohmann::json({"smooth"}));
    EXPECT_NE(ReadText(out + "/job.log").find("smoothed"), std::string::npos);
    // The summary table names the log as done, progress went to stderr.
    EXPECT_NE(First().out.find(p.stem), std::string::npos) << First().out;
  }
  EXPECT_NE(First().out.find("3 ok, 0 skipped, 0 failed"), std::string::npos) << First().out;
  EXPECT_NE(First().err.find("[3/3] ok"), std::string::npos) << First().err;
  EXPECT_NE(First().err.find("1 .csv file(s)"), std::string::npos) << First().err;
  // Nothing but the per-log directories: no temporary directory, no failure log.
  EXPECT_EQ(FilesBelow(*dir_ + "/out1").size(), 3u * 4u);
  // The user's own --threads=N replaces the batch's default instead of clashing with it.
  const std::string out = *dir_ + "/out_threads";
  const RunResult r = RunMimu(*dir_, "batch --jobs '" + WriteJobList("jobs_threads.txt") +
                                         "' --out-dir '" + out + "' --only 1 smooth --threads=1");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_EQ(ReadText(out + "/a_first/smoothed.csv"),
            ReadText(*dir_ + "/out1/a_first/smoothed.csv"));
}

TEST_F(BatchCliTest, TwoJobsAtOnceGiveTheSameOutputs) {
  ASSERT_EQ(First().code, 0) << First().err;
  const std::string out2 = *dir_ + "/out2";
  const RunResult r =
      RunMimu(*dir_, "batch --input-dir '" + *dir_ + "/in' --out-dir '" + out2 + "' -j 2 smooth");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.err.find("-j 2"), std::string::npos) << r.err;
  ExpectSameOutputs(*dir_ + "/out1", out2);
  // --compare agrees, and finds one changed byte.
  RunResult c = RunMimu(*dir_, "batch --out-dir '" + *dir_ + "/out1' --compare '" + out2 + "'");
  EXPECT_EQ(c.code, 0) << c.out << c.err;
  EXPECT_NE(c.out.find("identical: 3 logs, 9 files"), std::string::npos) << c.out;
  const std::string changed = out2 + "/b_second/smoothed.csv";
  std::string text = ReadText(changed);
  const size_t digit = text.find_first_of("123456789", text.find('\n'));
  text[digit] = text[digit] == '9' ? '8' : '9';
  std::ofstream(changed, std::ios::binary) << text;
  c = RunMimu(*dir_, "batch --out-dir '" + *dir_ + "/out1' --compare '" + out2 + "'");
  EXPECT_NE(c.code, 0);
  EXPECT_NE(c.out.find("b_second/smoothed.csv: differs"), std::string::npos) << c.out;
  EXPECT_NE(c.err.find("1 difference(s)"), std::string::npos) << c.err;
}

TEST_F(BatchCliTest, ResumesAndOneBadLogFailsAlone) {
  ASSERT_EQ(First().code, 0) << First().err;
  // A log with a broken line 5, and out1's outputs less one log's: that log is redone, the
  // two complete ones are skipped, the bad one fails with its reason.
  const std::string bad = *dir_ + "/bad.csv";
  {
    std::ofstream f(bad);
    f << "t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n";
    for (int k = 0; k < 10; ++k) {
      f << 0.01 * k << ",0,0,0," << (k == 3 ? "abc" : "0") << ",0,9.81\n";
    }
  }
  const std::string out = *dir_ + "/out_resume";
  fs::copy(*dir_ + "/out1", out, fs::copy_options::recursive);
  fs::remove_all(out + "/b_second");
  // What a batch killed outright (SIGKILL) leaves: a temporary directory of a pid now gone
  // (pids stay below 2^22 on Linux), and one of a live process (this test's), kept.
  char host[256] = "";
  gethostname(host, sizeof(host) - 1);
  const std::string stale = out + "/b_second.tmp-" + host + "-99999999";
  const std::string live = out + "/b_second.tmp-" + host + "-" + std::to_string(getpid());
  fs::create_directories(stale);
  std::ofstream(stale + "/smoothed.csv") << "t,qw\n";
  fs::create_directories(live);
  const auto kept_time = fs::last_write_time(out + "/a_first/smoothed.csv");
  const std::string jobs = WriteJobList("jobs_bad.txt", "bad.csv\tbad\n");
  const std::string args = "batch --jobs '" + jobs + "' --out-dir '" + out + "' -j 2 smooth";
  RunResult r = RunMimu(*dir_, args);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("1 ok, 2 skipped, 1 failed"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("bad.csv:5:5: field 'acc_x' is not a number: 'abc'"), std::string::npos)
      << r.out;
  EXPECT_NE(r.err.find("mimu: error: 1 of 4 job(s) failed"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("failed bad"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out + "/bad"));
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::remove(live));
  EXPECT_NE(ReadText(out + "/bad.failed.log").find("is not a number"), std::string::npos);
  EXPECT_EQ(fs::last_write_time(out + "/a_first/smoothed.csv"), kept_time);
  fs::remove(out + "/bad.failed.log");
  ExpectSameOutputs(*dir_ + "/out1", out);

  // Again: everything complete is skipped; the bad log fails again.
  r = RunMimu(*dir_, args);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("0 ok, 3 skipped, 1 failed"), std::string::npos) << r.out;
  // Job 2 alone (as a Slurm array task runs it): skipped, exit 0.
  r = RunMimu(*dir_, "batch --jobs '" + jobs + "' --out-dir '" + out + "' --only 2 smooth");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("0 ok, 1 skipped, 0 failed"), std::string::npos) << r.out;
  // Other arguments are another job: refused, the outputs kept.
  r = RunMimu(*dir_,
              "batch --jobs '" + jobs + "' --out-dir '" + out + "' --only 1 smooth --strict");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("holds the outputs of another job"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::remove(out + "/bad.failed.log"));  // from the second run
  ExpectSameOutputs(*dir_ + "/out1", out);
}

TEST_F(BatchCliTest, GnuParallelRunsTheSameJobs) {
  ASSERT_EQ(First().code, 0) << First().err;
  if (std::system("command -v parallel > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "GNU parallel is not installed (Debian package 'parallel', in "
                    "scripts/install_deps.sh)";
  }
  // The README's recipes: the job list from --input-dir, then (1) the printed commands and
  // (2) one --only task per job number, each through `parallel -j 2`.
  const std::string jobs = *dir_ + "/jobs_parallel.txt";
  RunResult r = RunMimu(*dir_, "batch --input-dir '" + *dir_ + "/in' --print-jobs");
  ASSERT_EQ(r.code, 0) << r.err;
  std::ofstream(jobs) << r.out;
  ASSERT_EQ(testing::CountLines(r.out), 3) << r.out;
  const std::string mimu = "'" + MimuBinary() + "'";
  const std::string log = *dir_ + "/parallel_log.txt";
  int rc = std::system((mimu + " batch --jobs '" + jobs + "' --out-dir '" + *dir_ +
                        "/out_par1' --print-commands smooth | parallel -j 2 > '" + log + "' 2>&1")
                           .c_str());
  ASSERT_EQ(rc, 0) << ReadText(log);
  ExpectSameOutputs(*dir_ + "/out1", *dir_ + "/out_par1");
  rc = std::system(("seq 1 3 | parallel -j 2 " + mimu + " batch --jobs '" + jobs + "' --out-dir '" +
                    *dir_ + "/out_par2' --only {} smooth > '" + log + "' 2>&1")
                       .c_str());
  ASSERT_EQ(rc, 0) << ReadText(log);
  ExpectSameOutputs(*dir_ + "/out1", *dir_ + "/out_par2");
}

TEST_F(BatchCliTest, FilterBatchEqualsTheFilterRunDirectly) {
  const std::string out = *dir_ + "/out_filter";
  const RunResult r = RunMimu(*dir_, "batch --jobs '" + WriteJobList("jobs_filter.txt") +
                                         "' --out-dir '" + out + "' -j 2 filter --method iecf");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  for (const Piece& p : kPieces) {
    SCOPED_TRACE(p.stem);
    const std::string ref = *dir_ + "/direct_iecf.csv";
    const RunResult d =
        RunMimu(*dir_, "filter --method iecf --input '" + Input(p.stem) + "' --out '" + ref + "'");
    ASSERT_EQ(d.code, 0) << d.err;
    EXPECT_EQ(ReadText(out + "/" + p.stem + "/filtered.csv"), ReadText(ref));
  }
}

TEST_F(BatchCliTest, CalibrateBatchEqualsCalibrateRunDirectly) {
  // Two simulated calibration routines (the excerpt turns too little for a magnetometer fit);
  // each directory also holds mocap.csv and truth.csv, which are not IMU logs.
  const std::string in = *dir_ + "/cal";
  for (const std::string seed : {"1", "2"}) {
    const RunResult r = RunMimu(*dir_, "simulate --scenario calibration --seed " + seed +
                                           " --out-dir '" + in + "/s" + seed + "'");
    ASSERT_EQ(r.code, 0) << r.err;
  }
  const std::string out = *dir_ + "/out_cal";
  const RunResult r =
      RunMimu(*dir_, "batch --input-dir '" + in + "' --out-dir '" + out + "' -j 2 calibrate");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.err.find("4 .csv file(s)"), std::string::npos) << r.err;
  for (const std::string stem : {"s1/imu", "s2/imu"}) {
    SCOPED_TRACE(stem);
    const std::string ref = *dir_ + "/direct_calibration.json";
    const RunResult d =
        RunMimu(*dir_, "calibrate --input '" + in + "/" + stem + ".csv' --out '" + ref + "'");
    ASSERT_EQ(d.code, 0) << d.err;
    EXPECT_EQ(ReadText(out + "/" + stem + "/calibration.json"), ReadText(ref));
  }
}

TEST_F(BatchCliTest, StopSignalLeavesNoPartialOutput) {
  ASSERT_EQ(First().code, 0) << First().err;
  // A log that is a FIFO nobody writes: its job blocks until the batch is told to stop.
  const std::string fifo = *dir_ + "/never.csv";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  const std::string jobs = WriteJobList("jobs_stop.txt", "never.csv\tnever\n");
  const std::string out = *dir_ + "/out_stop", log = *dir_ + "/stop_log.txt";
  std::vector<std::string> args = {MimuBinary(), "batch", "--jobs", jobs,    "--out-dir",
                                   out,          "-j",    "2",      "smooth"};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = -1;
  ASSERT_EQ(posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  // Stop once the three good logs are done and the FIFO's job is the one left running.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline &&
         !(fs::exists(out + "/sub/c_third") && fs::exists(out + "/a_first") &&
           fs::exists(out + "/b_second"))) {
    usleep(20000);
  }
  usleep(200000);
  ASSERT_EQ(kill(pid, SIGTERM), 0);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_NE(ReadText(log).find("mimu: error: batch: stopped by signal 15"), std::string::npos)
      << ReadText(log);
  // The finished logs are kept (and equal the reference run's); nothing of the stopped one.
  std::vector<std::string> files = FilesBelow(out);
  EXPECT_EQ(files.size(), 3u * 4u) << ::testing::PrintToString(files);
  ExpectSameOutputs(*dir_ + "/out1", out);
}

TEST_F(BatchCliTest, BadUsageIsOneLineError) {
  const std::string in = "--input-dir '" + *dir_ + "/in' ";
  const std::string out = "--out-dir '" + *dir_ + "/out_err' ";
  const std::string jobs = *dir_ + "/jobs_err.txt";
  std::ofstream(jobs) << "a.csv\tx\n\nb.csv\t../up\n";
  const std::string dup = *dir_ + "/jobs_dup.txt";
  std::ofstream(dup) << "a.csv\n# comment\nsub/a.mat\n";
  const std::string nested = *dir_ + "/jobs_nested.txt";
  std::ofstream(nested) << "a.csv\tx\nb.csv\tx/y\n";
  ExpectOneLineErrors(
      *dir_, {
                 {"batch " + out + "smooth", "exactly one of --jobs"},
                 {"batch " + in + "--jobs x " + out + "smooth", "exactly one"},
                 {"batch " + in + out, "name the subcommand"},
                 {"batch " + in + out + "align", "'align' cannot run in a batch"},
                 {"batch " + in + out + "smooth --out x.csv", "--out: the batch"},
                 {"batch " + in + out + "smooth --covariance=c.csv", "--covariance"},
                 {"batch " + in + "smooth", "--out-dir is required"},
                 {"batch --jobs '" + WriteJobList("jobs_ok.txt") + "' " + out + "--only 4 smooth",
                  "the job list has 3"},
                 {"batch --jobs '" + jobs + "' " + out + "smooth",
                  "jobs_err.txt:3: the output stem '../up'"},
                 {"batch --jobs '" + dup + "' " + out + "smooth",
                  "jobs_dup.txt:3: output stem 'a' is already used by"},
                 {"batch --jobs '" + nested + "' " + out + "smooth",
                  "jobs_nested.txt:2: output stem 'x/y' lies inside the output directory of 'x'"},
                 {"batch --jobs '" + *dir_ + "/none.txt' " + out + "smooth",
                  "none.txt: cannot open the job list"},
             });
  EXPECT_FALSE(fs::exists(*dir_ + "/out_err"));
}

}  // namespace
}  // namespace mimu
