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
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"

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

struct CommandRegistrar {
  CommandRegistrar(const char* name, RegisterFn fn) { CommandRegistry().emplace_back(name, fn); }
};

}  // namespace mimu::apps

#endif  // MIMU_APPS_COMMANDS_H_
