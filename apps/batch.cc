// `mimu batch`: one subcommand (smooth, calibrate, filter) over many logs. Each job runs this
// same binary as a child process (`mimu smooth --input LOG --out TMP/...`): the exact code path
// of the subcommand, real parallelism for -j N (the smoother is single-threaded here), and a log
// whose run aborts (a CHECK, a crash) fails alone. A job writes into a temporary directory that
// is renamed to OUT/<stem>/ once every output and the manifest batch.json are in it, so a
// present OUT/<stem>/ is complete and a later run skips it (resumable). The job list and the
// per-log outputs are documented in data/README.md.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "apps/commands.h"
#include "core/error.h"
#include "core/io/csv.h"
#include "core/io/json_io.h"
#include "eval/tables.h"

extern char** environ;

namespace mimu::apps {
namespace {

namespace fs = std::filesystem;

/// The manifest every completed per-log directory holds; its presence marks the directory as
/// written by a batch job (the directory itself appears only complete, by rename).
constexpr const char* kManifest = "batch.json";
/// The job's stdout and stderr, kept beside its outputs (a record of the run, not a result).
constexpr const char* kJobLog = "job.log";

/// A subcommand the batch can run: the output options it sets per log (option, file name in
/// OUT/<stem>/), options it adds unless the user gives them, and the keys of its JSON outputs
/// that record the run rather than the result (wall times), which --compare leaves out.
struct BatchCommand {
  std::string name;
  std::vector<std::pair<std::string, std::string>> outputs;
  std::vector<std::pair<std::string, std::string>> defaults;
  std::vector<std::string> forbidden;  ///< further options naming one file for every log
  std::map<std::string, std::vector<std::string>> run_keys;
};

const std::vector<BatchCommand>& BatchCommands() {
  // smooth: one Ceres thread per job (--threads 1), so the batch's parallelism is over logs
  // and the result does not depend on -j or the machine (a multi-threaded Ceres sums the
  // gradient in scheduling order).
  static const std::vector<BatchCommand> commands = {
      {"smooth",
       {{"--out", "smoothed.csv"}, {"--summary", "summary.json"}},
       {{"--threads", "1"}},
       {"--covariance"},
       {{"summary.json", {"solve_time_s", "total_time_s", "stage_times"}}}},
      {"calibrate", {{"--out", "calibration.json"}}, {}, {}, {}},
      {"filter", {{"--out", "filtered.csv"}}, {}, {}, {}},
  };
  return commands;
}

const BatchCommand* FindCommand(const std::string& name) {
  for (const BatchCommand& c : BatchCommands()) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

struct Job {
  std::string input;  ///< the log, as the child process is given it
  std::string stem;   ///< OUT/<stem>/ holds its outputs (a relative path)
  std::string where;  ///< "FILE:LINE" of its job-list line, or the file found by --input-dir
};

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

/// Empty when `stem` can name a directory below OUT, else what is wrong with it.
std::string StemProblem(const std::string& stem) {
  if (stem.empty()) return "the output stem is empty";
  const fs::path p(stem);
  if (p.is_absolute()) return "the output stem '" + stem + "' is an absolute path";
  for (const fs::path& part : p) {
    const std::string s = part.string();
    if (s.empty() || s == "." || s == ".." || s[0] == '.') {
      return "the output stem '" + stem + "' has an empty, '.', '..' or hidden component";
    }
  }
  return "";
}

/// Refuses a stem inside another's directory ("a" and "a/b"): a per-log directory appears by
/// one rename and holds that log's outputs only.
void CheckNoNestedStems(const std::map<std::string, std::string>& stems) {
  for (auto it = stems.begin(); it != stems.end(); ++it) {
    for (auto next = std::next(it); next != stems.end(); ++next) {
      if (next->first.rfind(it->first + "/", 0) != 0) continue;
      throw Error(next->second + ": output stem '" + next->first +
                  "' lies inside the output directory of '" + it->first + "' (" + it->second + ")");
    }
  }
}

/// Adds a job, refusing a stem used before (two logs would share one output directory).
void AddJob(Job job, std::vector<Job>* jobs, std::map<std::string, std::string>* stems) {
  const std::string problem = StemProblem(job.stem);
  if (!problem.empty()) throw Error(job.where + ": " + problem);
  const auto [it, fresh] = stems->emplace(job.stem, job.where);
  if (!fresh) {
    throw Error(job.where + ": output stem '" + job.stem + "' is already used by " + it->second);
  }
  jobs->push_back(std::move(job));
}

/// The job list: one line per log, `INPUT` or `INPUT<TAB>STEM` (stem default: the file name
/// without extension); blank lines and lines starting with '#' are skipped. A relative INPUT
/// is relative to the job list's directory, so the list works from any working directory.
std::vector<Job> ReadJobList(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open the job list: " + std::strerror(errno));
  const fs::path base = fs::absolute(path).parent_path();
  std::vector<Job> jobs;
  std::map<std::string, std::string> stems;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string where = path + ":" + std::to_string(number);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (Trim(line).empty() || Trim(line)[0] == '#') continue;
    const size_t tab = line.find('\t');
    if (tab != std::string::npos && line.find('\t', tab + 1) != std::string::npos) {
      throw Error(where + ": more than two tab-separated fields (expected INPUT<TAB>STEM)");
    }
    const std::string input = Trim(line.substr(0, tab));
    if (input.empty()) throw Error(where + ": the input path is empty");
    fs::path p(input);
    if (p.is_relative()) p = base / p;
    const std::string stem =
        tab == std::string::npos ? fs::path(input).stem().string() : Trim(line.substr(tab + 1));
    AddJob({p.lexically_normal().string(), stem, where}, &jobs, &stems);
  }
  if (jobs.empty()) throw Error(path + ": the job list names no log");
  CheckNoNestedStems(stems);
  return jobs;
}

/// True when the CSV's header names the IMU log's required columns (data/README.md).
bool IsImuCsv(const fs::path& path) {
  std::ifstream in(path);
  std::string header;
  if (!std::getline(in, header)) return false;
  if (header.rfind("\xEF\xBB\xBF", 0) == 0) header = header.substr(3);
  std::set<std::string> names;
  std::stringstream ss(header);
  for (std::string name; std::getline(ss, name, ',');) names.insert(Trim(name));
  for (const char* c : {"t", "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z"}) {
    if (!names.count(c)) return false;
  }
  return true;
}

/// Every .mat file (BROAD trial) and IMU .csv below `dir`, sorted by path; the stem is the
/// path below `dir` without the extension. Hidden entries and `skip` (the output directory,
/// when it lies inside) are not searched.
std::vector<Job> ScanInputDir(const std::string& dir, const fs::path& skip) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error(dir + ": --input-dir is not a directory");
  const fs::path root = fs::absolute(dir).lexically_normal();
  std::vector<fs::path> files;
  int not_imu = 0;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator();
       ++it) {
    const fs::path& p = it->path();
    const std::string name = p.filename().string();
    if (name[0] == '.' || (it->is_directory() && fs::equivalent(p, skip, ec))) {
      if (it->is_directory()) it.disable_recursion_pending();
      continue;
    }
    if (!it->is_regular_file()) continue;
    if (p.extension() == ".mat") {
      files.push_back(p);
    } else if (p.extension() == ".csv") {
      if (IsImuCsv(p)) {
        files.push_back(p);
      } else {
        ++not_imu;
      }
    }
  }
  if (not_imu > 0) {
    std::cerr << "batch: " << not_imu << " .csv file(s) in " << dir
              << " without the IMU columns t, gyr_*, acc_* are not logs (skipped)\n";
  }
  std::sort(files.begin(), files.end());
  std::vector<Job> jobs;
  std::map<std::string, std::string> stems;
  for (const fs::path& f : files) {
    const fs::path rel = f.lexically_relative(root);
    AddJob({f.string(), (rel.parent_path() / rel.stem()).string(), f.string()}, &jobs, &stems);
  }
  if (jobs.empty()) throw Error(dir + ": no .mat or IMU .csv log found");
  CheckNoNestedStems(stems);
  return jobs;
}

/// Single-quoted for a POSIX shell.
std::string ShellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string JoinArgs(const std::vector<std::string>& args) {
  std::string s;
  for (const std::string& a : args) s += (s.empty() ? "" : " ") + ShellQuote(a);
  return s;
}

std::string ReadWholeFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The per-log directory's state before a job runs.
enum class OutputState { kMissing, kComplete, kForeign };

/// kComplete when OUT/<stem>/ holds the manifest of this command with every file it lists;
/// kForeign (with the reason) when it holds anything else.
OutputState InspectOutput(const fs::path& dir, const io::Json& expected, std::string* why) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return OutputState::kMissing;
  const fs::path manifest = dir / kManifest;
  if (!fs::exists(manifest, ec)) {
    *why = dir.string() + " exists but holds no " + kManifest +
           " (not a batch output); remove it or choose another --out-dir";
    return OutputState::kForeign;
  }
  const io::Json m = io::ReadJsonFile(manifest.string());
  if (m.value("input", "") != expected["input"] ||
      m.value("command", io::Json()) != expected["command"]) {
    *why = dir.string() + " holds the outputs of another job (" + manifest.string() + ": input " +
           m.value("input", "?") + ", command " + m.value("command", io::Json()).dump() +
           "); remove it or choose another --out-dir";
    return OutputState::kForeign;
  }
  for (const auto& f : m.value("files", io::Json::array())) {
    if (!fs::exists(dir / f.get<std::string>(), ec)) {
      *why = (dir / f.get<std::string>()).string() + " is missing though " + kManifest +
             " lists it; remove " + dir.string() + " to redo the log";
      return OutputState::kForeign;
    }
  }
  return OutputState::kComplete;
}

/// The signal (SIGINT, SIGTERM) that asked the batch to stop, 0 while none did.
volatile sig_atomic_t g_stop_signal = 0;
void OnStopSignal(int sig) { g_stop_signal = sig; }

/// Installs OnStopSignal for SIGINT and SIGTERM (without SA_RESTART, so waitpid returns).
void CatchStopSignals() {
  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

struct JobResult {
  std::string status = "failed";  ///< ok, skipped or failed
  double seconds = 0.0;           ///< wall time of the child, s (0 when skipped)
  std::string message;            ///< why it failed (or was skipped)
};

/// A job between its start and its end.
struct RunningJob {
  int index = 0;
  pid_t pid = -1;
  fs::path final_dir, tmp_dir;
  io::Json manifest;
  std::chrono::steady_clock::time_point start;
};

/// The error line of a failed child's log: its last "mimu: error:" line, else its last line.
std::string ErrorLineOf(const std::string& log) {
  std::string last, error;
  std::stringstream ss(log);
  for (std::string line; std::getline(ss, line);) {
    if (Trim(line).empty()) continue;
    last = Trim(line);
    if (last.rfind("mimu: error: ", 0) == 0) error = last.substr(13);
  }
  return error.empty() ? (last.empty() ? "no output" : last) : error;
}

struct BatchOptions {
  std::string jobs_file, input_dir, out_dir, compare;
  int parallel = 1;
  int only = 0;
  bool print_jobs = false;
  bool print_commands = false;
  std::vector<std::string> command;  ///< the subcommand and its arguments
};

class BatchRunner {
 public:
  BatchRunner(const BatchOptions& o, std::vector<Job> jobs, const BatchCommand& cmd)
      : o_(o), jobs_(std::move(jobs)), cmd_(cmd), out_(fs::absolute(o.out_dir)) {
    user_args_.assign(o.command.begin() + 1, o.command.end());
    for (const auto& d : cmd_.defaults) {
      // A named copy: C++17 lambdas cannot capture structured bindings (clang refuses).
      const std::string& option = d.first;
      const bool given = std::any_of(user_args_.begin(), user_args_.end(), [&](const auto& a) {
        return a == option || a.rfind(option + "=", 0) == 0;
      });
      if (!given) {
        user_args_.push_back(option);
        user_args_.push_back(d.second);
      }
    }
    char host[256] = "host";
    gethostname(host, sizeof(host) - 1);
    host_ = host;
    tag_ = host_ + "-" + std::to_string(getpid());
    self_ = fs::read_symlink("/proc/self/exe").string();
  }

  /// Runs the jobs `indices` (0-based), at most o_.parallel at once; returns the results.
  std::vector<JobResult> Run(const std::vector<int>& indices) {
    std::vector<JobResult> results(jobs_.size());
    std::map<pid_t, RunningJob> running;
    size_t next = 0, done = 0;
    while (done < indices.size()) {
      if (g_stop_signal != 0) Stop(&running);
      while (next < indices.size() && static_cast<int>(running.size()) < o_.parallel) {
        const int i = indices[next++];
        RunningJob r;
        JobResult immediate;
        if (Start(i, &r, &immediate)) {
          running.emplace(r.pid, std::move(r));
        } else {
          results[i] = immediate;
          Progress(++done, indices.size(), i, immediate);
        }
      }
      if (running.empty()) continue;
      int status = 0;
      const pid_t pid = waitpid(-1, &status, 0);
      if (pid < 0) {
        if (errno == EINTR) continue;  // a stop signal: handled at the top of the loop
        throw Error(std::string("batch: waitpid failed: ") + std::strerror(errno));
      }
      auto it = running.find(pid);
      if (it == running.end()) continue;
      const int i = it->second.index;
      try {
        results[i] = Finish(it->second, status);
      } catch (const Error& e) {  // writing the manifest or the failure log failed
        std::error_code ec;
        fs::remove_all(it->second.tmp_dir, ec);
        results[i] = JobResult{"failed", 0.0, e.what()};
      }
      running.erase(it);
      Progress(++done, indices.size(), i, results[i]);
    }
    return results;
  }

  const std::vector<Job>& jobs() const { return jobs_; }

 private:
  /// On SIGINT/SIGTERM: ends the running children, removes their temporary directories (no
  /// partial output) and throws; completed logs stay, so a rerun resumes.
  [[noreturn]] void Stop(std::map<pid_t, RunningJob>* running) {
    const int sig = g_stop_signal;
    for (const auto& [pid, r] : *running) kill(pid, SIGTERM);
    std::error_code ec;
    for (const auto& [pid, r] : *running) {
      int status = 0;
      while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
      }
      fs::remove_all(r.tmp_dir, ec);
    }
    throw Error(std::string("batch: stopped by signal ") + std::to_string(sig) + " (" +
                strsignal(sig) + "); " + std::to_string(running->size()) +
                " running job(s) ended without output; completed logs are kept");
  }

  /// Removes the temporary directories of `final_dir` left by a batch on this host that was
  /// killed outright (its pid no longer exists), so no partial output outlives it. Those of
  /// live processes and of other hosts (a shared file system) are left alone.
  void RemoveStaleTemporaries(const fs::path& final_dir) const {
    const std::string prefix = final_dir.filename().string() + ".tmp-" + host_ + "-";
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(final_dir.parent_path(), ec)) {
      const std::string name = e.path().filename().string();
      if (name.rfind(prefix, 0) != 0) continue;
      const std::string pid = name.substr(prefix.size());
      if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos) continue;
      if (kill(static_cast<pid_t>(std::stol(pid)), 0) != 0 && errno == ESRCH) {
        fs::remove_all(e.path(), ec);
      }
    }
  }

  /// Starts job i; false (with `result`) when it needs no child: complete or refused.
  bool Start(int i, RunningJob* r, JobResult* result) {
    const Job& job = jobs_[i];
    r->index = i;
    r->final_dir = out_ / job.stem;
    r->manifest = io::Json{{"version", 1},
                           {"input", job.input},
                           {"command", o_.command},
                           {"mimu_version", MIMU_VERSION}};
    std::string why;
    OutputState state = OutputState::kForeign;
    try {
      state = InspectOutput(r->final_dir, r->manifest, &why);
    } catch (const Error& e) {  // an unreadable manifest fails this log only
      why = e.what();
    }
    switch (state) {
      case OutputState::kComplete:
        result->status = "skipped";
        result->message = "outputs complete";
        return false;
      case OutputState::kForeign:
        result->message = why;
        return false;
      case OutputState::kMissing:
        break;
    }
    std::error_code ec;
    fs::create_directories(r->final_dir.parent_path(), ec);
    RemoveStaleTemporaries(r->final_dir);
    r->tmp_dir = r->final_dir;
    r->tmp_dir += ".tmp-" + tag_;
    fs::remove_all(r->tmp_dir, ec);
    if (!fs::create_directory(r->tmp_dir, ec)) {
      result->message =
          r->tmp_dir.string() + ": cannot create the job's directory: " + ec.message();
      return false;
    }
    std::vector<std::string> args = {self_, cmd_.name, "--input", job.input};
    io::Json files = io::Json::array();
    for (const auto& [option, file] : cmd_.outputs) {
      args.push_back(option);
      args.push_back((r->tmp_dir / file).string());
      files.push_back(file);
    }
    r->manifest["files"] = files;
    args.insert(args.end(), user_args_.begin(), user_args_.end());
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    // The child reads nothing and writes stdout and stderr into the job's log.
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    const std::string log = (r->tmp_dir / kJobLog).string();
    posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    r->start = std::chrono::steady_clock::now();
    const int rc = posix_spawn(&r->pid, self_.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) {
      fs::remove_all(r->tmp_dir, ec);
      result->message = self_ + ": cannot start the job: " + std::strerror(rc);
      return false;
    }
    return true;
  }

  /// Completes a job whose child exited: publishes its directory, or removes it on failure
  /// (keeping the child's log as OUT/<stem>.failed.log).
  JobResult Finish(const RunningJob& r, int status) {
    JobResult res;
    res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - r.start).count();
    const std::string log = ReadWholeFile(r.tmp_dir / kJobLog);
    std::error_code ec;
    fs::path failed_log = r.final_dir;
    failed_log += ".failed.log";
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
      for (const auto& f : r.manifest["files"]) {
        if (!fs::exists(r.tmp_dir / f.get<std::string>(), ec)) {
          res.message = "exited 0 without writing " + f.get<std::string>();
        }
      }
      if (res.message.empty()) {
        io::WriteJsonFile((r.tmp_dir / kManifest).string(), r.manifest);
        fs::rename(r.tmp_dir, r.final_dir, ec);
        if (!ec) {
          fs::remove(failed_log, ec);
          res.status = "ok";
          return res;
        }
        // Another run (a second batch, a cluster task) published the same log first.
        std::string why;
        if (InspectOutput(r.final_dir, r.manifest, &why) == OutputState::kComplete) {
          fs::remove_all(r.tmp_dir, ec);
          res.status = "skipped";
          res.message = "completed by another run meanwhile";
          return res;
        }
        res.message = r.final_dir.string() + ": cannot publish the outputs: " + ec.message();
      }
    } else if (WIFEXITED(status)) {
      res.message = ErrorLineOf(log);
    } else {
      res.message = "killed by signal " + std::to_string(WTERMSIG(status)) + " (" +
                    strsignal(WTERMSIG(status)) + "): " + ErrorLineOf(log);
    }
    fs::remove_all(r.tmp_dir, ec);
    io::WriteFileAtomic(failed_log.string(), log);
    return res;
  }

  void Progress(size_t done, size_t total, int i, const JobResult& r) const {
    std::cerr << "[" << done << "/" << total << "] " << r.status << " " << jobs_[i].stem;
    if (r.status == "ok" || r.status == "failed") {
      std::cerr << " (" << eval::FormatNumber(r.seconds, 1) << " s)";
    }
    if (r.status == "failed") std::cerr << ": " << r.message;
    std::cerr << "\n";
  }

  const BatchOptions& o_;
  std::vector<Job> jobs_;
  const BatchCommand& cmd_;
  fs::path out_;
  std::vector<std::string> user_args_;
  std::string host_;  ///< this machine's name
  std::string tag_;   ///< host-pid: the temporary directories of this run
  std::string self_;  ///< this binary, run for every job
};

/// Every per-log directory (one holding batch.json) below `root`, as stems.
std::set<std::string> PublishedStems(const fs::path& root) {
  std::set<std::string> stems;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator();
       ++it) {
    if (it->is_regular_file() && it->path().filename() == kManifest) {
      stems.insert(it->path().parent_path().lexically_relative(root).string());
    }
  }
  return stems;
}

/// --compare: the per-log outputs of two batch runs, file for file. job.log is a record of the
/// run and left out, as are the wall-time keys of a command's JSON outputs (BatchCommand).
void Compare(const std::string& a_dir, const std::string& b_dir) {
  std::error_code ec;
  for (const std::string& d : {a_dir, b_dir}) {
    if (!fs::is_directory(d, ec)) throw Error(d + ": not a directory");
  }
  const std::set<std::string> a = PublishedStems(a_dir), b = PublishedStems(b_dir);
  std::vector<std::string> diffs;
  int files = 0;
  for (const std::string& stem : a) {
    if (!b.count(stem)) diffs.push_back(stem + ": only in " + a_dir);
  }
  for (const std::string& stem : b) {
    if (!a.count(stem)) {
      diffs.push_back(stem + ": only in " + b_dir);
      continue;
    }
    const fs::path da = fs::path(a_dir) / stem, db = fs::path(b_dir) / stem;
    const io::Json manifest = io::ReadJsonFile((da / kManifest).string());
    const BatchCommand* cmd = nullptr;
    if (manifest.contains("command") && manifest["command"].is_array() &&
        !manifest["command"].empty()) {
      cmd = FindCommand(manifest["command"][0].get<std::string>());
    }
    std::set<std::string> names;
    for (const fs::path& d : {da, db}) {
      for (const auto& e : fs::directory_iterator(d)) names.insert(e.path().filename().string());
    }
    for (const std::string& name : names) {
      if (name == kJobLog) continue;
      ++files;
      if (!fs::exists(da / name, ec) || !fs::exists(db / name, ec)) {
        diffs.push_back(stem + "/" + name + ": only in " +
                        (fs::exists(da / name, ec) ? a_dir : b_dir));
        continue;
      }
      const auto keys = cmd ? cmd->run_keys.find(name)
                            : std::map<std::string, std::vector<std::string>>::const_iterator();
      if (cmd && keys != cmd->run_keys.end()) {
        io::Json ja = io::ReadJsonFile((da / name).string());
        io::Json jb = io::ReadJsonFile((db / name).string());
        for (const std::string& k : keys->second) {
          ja.erase(k);
          jb.erase(k);
        }
        if (ja != jb) diffs.push_back(stem + "/" + name + ": differs (wall-time keys left out)");
      } else if (ReadWholeFile(da / name) != ReadWholeFile(db / name)) {
        diffs.push_back(stem + "/" + name + ": differs");
      }
    }
  }
  for (const std::string& d : diffs) std::cout << d << "\n";
  if (!diffs.empty()) {
    throw Error(std::to_string(diffs.size()) + " difference(s) between " + a_dir + " and " + b_dir +
                " (listed above)");
  }
  std::cout << "identical: " << a.size() << " logs, " << files << " files (" << kJobLog
            << " and wall times left out)\n";
}

void Run(const BatchOptions& o) {
  // Each log's outputs appear by one directory rename when its job succeeded; a failed log
  // must not take the others' outputs with it, so the batch's own files are not staged.
  io::LeaveOutputTransaction();
  if (!o.compare.empty()) {
    if (o.out_dir.empty()) throw Error("--compare needs --out-dir (the other run's outputs)");
    Compare(o.out_dir, o.compare);
    return;
  }
  if (o.jobs_file.empty() == o.input_dir.empty()) {
    throw Error("give exactly one of --jobs FILE and --input-dir DIR");
  }
  // The command is checked before the logs are looked for, so a usage error comes first.
  const BatchCommand* cmd = nullptr;
  if (!o.print_jobs) {
    if (o.command.empty()) {
      throw Error(
          "name the subcommand to run after the batch options: smooth, calibrate or filter");
    }
    cmd = FindCommand(o.command[0]);
    if (!cmd) {
      throw Error("'" + o.command[0] + "' cannot run in a batch (smooth, calibrate or filter)");
    }
    for (size_t k = 1; k < o.command.size(); ++k) {
      const std::string& a = o.command[k];
      const std::string option = a.substr(0, a.find('='));
      bool sets_output = option == "--input";
      for (const auto& out_opt : cmd->outputs) sets_output |= option == out_opt.first;
      for (const std::string& f : cmd->forbidden) sets_output |= option == f;
      if (sets_output) {
        throw Error(option + ": the batch sets the input and outputs of '" + cmd->name +
                    "' itself (one directory per log under --out-dir)");
      }
    }
    if (o.out_dir.empty()) throw Error("--out-dir is required to run a batch");
  }
  const fs::path out = o.out_dir.empty() ? fs::path() : fs::absolute(o.out_dir).lexically_normal();
  std::vector<Job> jobs =
      o.jobs_file.empty() ? ScanInputDir(o.input_dir, out) : ReadJobList(o.jobs_file);
  if (o.print_jobs) {
    for (const Job& j : jobs) std::cout << j.input << "\t" << j.stem << "\n";
    return;
  }
  const int total = static_cast<int>(jobs.size());
  if (o.print_commands) {
    // One shell command per job, each running that job alone: for GNU parallel (also over
    // machines with --sshlogin, on a shared file system) or any scheduler.
    const std::string self = fs::read_symlink("/proc/self/exe").string();
    const std::string source = o.jobs_file.empty()
                                   ? "--input-dir " + ShellQuote(fs::absolute(o.input_dir).string())
                                   : "--jobs " + ShellQuote(fs::absolute(o.jobs_file).string());
    for (int k = 1; k <= total; ++k) {
      std::cout << ShellQuote(self) << " batch " << source << " --out-dir "
                << ShellQuote(out.string()) << " --only " << k << " " << JoinArgs(o.command)
                << "\n";
    }
    return;
  }
  if (o.only > total) {
    throw Error("--only " + std::to_string(o.only) + ": the job list has " + std::to_string(total) +
                " job(s)");
  }
  std::error_code ec;
  fs::create_directories(out, ec);
  if (!fs::is_directory(out, ec)) throw Error(o.out_dir + ": cannot create the output directory");
  BatchOptions run = o;
  run.parallel = o.parallel > 0
                     ? o.parallel
                     : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  std::vector<int> indices;
  for (int i = 0; i < total; ++i) {
    if (o.only == 0 || i + 1 == o.only) indices.push_back(i);
  }
  BatchRunner runner(run, std::move(jobs), *cmd);
  CatchStopSignals();
  std::cerr << "batch: " << indices.size() << " job(s) of " << total << ", " << cmd->name << ", -j "
            << run.parallel << ", outputs in " << out.string() << "\n";
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<JobResult> results = runner.Run(indices);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // The table of eval/tables.h, with the error appended left-aligned to each row's line.
  eval::TextTable table({"log", "job", "status", "seconds"});
  std::vector<std::string> errors = {"error", ""};  // header line, rule line, then the rows
  std::map<std::string, int> counts;
  for (int i : indices) {
    const JobResult& r = results[i];
    ++counts[r.status];
    table.AddRow({runner.jobs()[i].stem, std::to_string(i + 1), r.status,
                  r.status == "skipped" ? "-" : eval::FormatNumber(r.seconds, 1)});
    errors.push_back(r.status == "failed" ? r.message : "");
  }
  std::stringstream lines(table.Format());
  size_t row = 0;
  for (std::string line; std::getline(lines, line); ++row) {
    const std::string& e = row < errors.size() ? errors[row] : std::string();
    std::cout << line << (e.empty() ? "" : "  " + e) << "\n";
  }
  std::cout << counts["ok"] << " ok, " << counts["skipped"] << " skipped, " << counts["failed"]
            << " failed; wall time " << eval::FormatNumber(wall, 1) << " s\n";
  if (counts["failed"] > 0) {
    throw Error(std::to_string(counts["failed"]) + " of " + std::to_string(indices.size()) +
                " job(s) failed (table above; each child's output in OUT/<stem>.failed.log)");
  }
}

void Register(CLI::App& app) {
  auto o = std::make_shared<BatchOptions>();
  CLI::App* cmd = app.add_subcommand(
      "batch",
      "Run smooth, calibrate or filter over many logs: resumable, one directory per log, "
      "-j N in parallel (`mimu batch [options] smooth [smooth options]`)");
  cmd->add_option("--jobs", o->jobs_file,
                  "job list: one log per line, INPUT or INPUT<TAB>STEM (data/README.md)");
  cmd->add_option("--input-dir", o->input_dir,
                  "run every .mat trial and IMU .csv below this directory instead");
  cmd->add_option("--out-dir", o->out_dir, "outputs: OUT/<stem>/ per log");
  cmd->add_option("-j,--parallel", o->parallel, "jobs at once (0: one per core)")
      ->default_val(1)
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--only", o->only,
                  "run job K of the list only (1-based; e.g. $SLURM_ARRAY_TASK_ID)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--print-jobs", o->print_jobs,
                "print the job list (absolute INPUT<TAB>STEM lines) and exit");
  cmd->add_flag("--print-commands", o->print_commands,
                "print one shell command per job (for GNU parallel) and exit");
  cmd->add_option("--compare", o->compare,
                  "compare --out-dir with this other run's outputs, file for file, and exit");
  // Everything from the subcommand's name on is the subcommand's, passed to each job.
  cmd->prefix_command();
  cmd->callback([o, cmd] {
    o->command = cmd->remaining();
    Run(*o);
  });
}

const CommandRegistrar kRegistrar("batch", &Register);

}  // namespace
}  // namespace mimu::apps
