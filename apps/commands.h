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

/// Reads an IMU log (io::ReadImuAny) and checks it (core/imu_checks.h): each finding is a
/// "warning: ..." line on stderr, or, with `strict` (the subcommands' --strict), an error.
inline ImuLog ReadImuChecked(const std::string& path, bool strict) {
  ImuLog log = io::ReadImuAny(path);
  const std::vector<std::string> findings = CheckImuLog(log, path);
  if (strict && !findings.empty()) {
    throw Error(
        findings.front() +
        (findings.size() > 1 ? " (and " + std::to_string(findings.size() - 1) + " more)" : "") +
        "; refused under --strict");
  }
  for (const std::string& f : findings) std::cerr << "warning: " << f << "\n";
  return log;
}

/// The --strict flag of every subcommand that reads an IMU log.
inline void AddStrictFlag(CLI::App* cmd, bool* strict) {
  cmd->add_flag("--strict", *strict,
                "refuse the IMU log when a plausibility check fails (unit, gap, saturation) "
                "instead of warning");
}

struct CommandRegistrar {
  CommandRegistrar(const char* name, RegisterFn fn) { CommandRegistry().emplace_back(name, fn); }
};

}  // namespace mimu::apps

#endif  // MIMU_APPS_COMMANDS_H_
