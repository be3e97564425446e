// The `mimu` subcommands. Each lives in its own file apps/<name>.cc, parses its options with
// CLI11 and calls library functions; no algorithms here. A file registers its subcommand with
// a file-local `const CommandRegistrar kRegistrar("name", &Register);` — main() adds every
// registered subcommand to the app. Callbacks throw mimu::Error on bad input, which main()
// turns into one stderr line and exit code 1.
#ifndef MIMU_APPS_COMMANDS_H_
#define MIMU_APPS_COMMANDS_H_

#include <CLI/CLI.hpp>
#include <filesystem>
#include <functional>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/imu_checks.h"
#include "core/io/broad_mat.h"

namespace mimu::apps {

using RegisterFn = void (*)(CLI::App& app);

/// The subcommands linked into this executable, in registration order.
inline std::vector<std::pair<std::string, RegisterFn>>& CommandRegistry() {
  static std::vector<std::pair<std::string, RegisterFn>> registry;
  return registry;
}

/// Throws mimu::Error when `out` names the same file as `input` (an output must never replace
/// the input it is computed from).
inline void RefuseOverwritingInput(const std::string& input, const std::string& out) {
  std::error_code ec;
  if (std::filesystem::exists(out, ec) && std::filesystem::equivalent(input, out, ec)) {
    throw Error(out + ": the output would overwrite the input " + input + "; choose another --out");
  }
}

/// Reads an IMU log (io::ReadImuAny) and checks it and its file (core/imu_checks.h
/// CheckImuFile): each finding is a
/// "warning: ..." line on stderr, or, with `strict` (the subcommands' --strict), an error.
inline ImuLog ReadImuChecked(const std::string& path, bool strict) {
  ImuLog log = io::ReadImuAny(path);
  const std::vector<std::string> findings = CheckImuFile(log, path);
  if (strict && !findings.empty()) {
    throw Error(
        findings.front() +
        (findings.size() > 1 ? " (and " + std::to_string(findings.size() - 1) + " more)" : "") +
        "; refused under --strict");
  }
  for (const std::string& f : findings) std::cerr << "warning: " << f << "\n";
  return log;
}

/// --gaps of the estimators (smooth, filter): what to do with timestamp gaps
/// (core/imu_checks.h). "warn" (default): the warning, the log estimated as one; "refuse": an
/// error naming the first gap; "split": each stretch between gaps estimated on its own (the
/// estimator starts afresh after a gap) and the outputs joined in time order.
inline void AddGapsOption(CLI::App* cmd, std::string* gaps) {
  cmd->add_option("--gaps", *gaps,
                  "timestamp gaps (steps > 5 median sample intervals): warn and estimate the "
                  "log as one, refuse, or split and estimate each stretch on its own")
      ->check(CLI::IsMember({"warn", "refuse", "split"}))
      ->capture_default_str();
}

/// The stretches to estimate for --gaps `mode`: one (warn), one or an error (refuse), or one per
/// stretch between gaps (split). A stretch of fewer than `min_samples` samples under split is
/// an error naming it.
inline std::vector<LogSegment> SegmentsForGaps(const ImuLog& log, const std::string& mode,
                                               const std::string& path, int min_samples) {
  const std::vector<LogSegment> seg = GapSegments(log);
  if (mode == "warn" || seg.size() == 1) return {LogSegment{0, log.size()}};
  if (mode == "refuse") throw Error(DescribeGaps(log, path) + "; refused under --gaps refuse");
  for (size_t i = 0; i < seg.size(); ++i) {
    if (seg[i].end - seg[i].begin < min_samples) {
      throw Error(path + ": --gaps split: stretch " + std::to_string(i + 1) + " of " +
                  std::to_string(seg.size()) + " (rows " + std::to_string(seg[i].begin + 2) + "-" +
                  std::to_string(seg[i].end + 1) + ") has " +
                  std::to_string(seg[i].end - seg[i].begin) + " samples, fewer than the " +
                  std::to_string(min_samples) + " an estimate needs");
    }
  }
  return seg;
}

/// The --strict flag of every subcommand that reads an IMU log.
inline void AddStrictFlag(CLI::App* cmd, bool* strict) {
  cmd->add_flag("--strict", *strict,
                "refuse the IMU log when a plausibility check fails (unit, gap, saturation), "
                "and any CSV input whose last line has no newline (cut short?), instead of "
                "warning");
}

/// For a trajectory or mocap CSV a subcommand has read (`rows` rows): a "warning: ..." line on
/// stderr when its last line has no newline, or with `strict` an error (core/imu_checks.h
/// DescribeUnterminatedCsv; IMU logs get it from ReadImuChecked).
inline void CheckCsvEnd(const std::string& path, int rows, bool strict) {
  const std::string finding = DescribeUnterminatedCsv(path, rows);
  if (finding.empty()) return;
  if (strict) throw Error(finding + "; refused under --strict");
  std::cerr << "warning: " << finding << "\n";
}

struct CommandRegistrar {
  CommandRegistrar(const char* name, RegisterFn fn) { CommandRegistry().emplace_back(name, fn); }
};

}  // namespace mimu::apps

#endif  // MIMU_APPS_COMMANDS_H_
