// The fuzz targets' shared harness: the readers take a path, so each input is written to one
// per-process file (in $TMPDIR or /tmp), and only mimu::Error may escape a reader. Anything
// else (a crash, a sanitizer report, another exception type, a CHECK) is a finding.
#ifndef MIMU_FUZZ_FUZZ_INPUT_H_
#define MIMU_FUZZ_FUZZ_INPUT_H_

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/error.h"

namespace mimu::fuzz {

/// The process's input file, named on first use, removed at exit.
inline std::string& InputPath() {
  static std::string path;
  return path;
}
inline void RemoveInput() { std::remove(InputPath().c_str()); }

/// Writes `data` to the process's input file ending in `suffix` (e.g. ".csv") and returns its
/// path. The file is overwritten on every call.
inline const std::string& WriteInput(const uint8_t* data, size_t size, const char* suffix) {
  std::string& path = InputPath();
  if (path.empty()) {
    const char* dir = std::getenv("TMPDIR");
    path = std::string(dir != nullptr && *dir != '\0' ? dir : "/tmp") + "/mimu_fuzz_" +
           std::to_string(::getpid()) + suffix;
    std::atexit(RemoveInput);
  }
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) std::abort();  // the harness itself cannot work: stop loudly
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

/// Runs `read` and swallows mimu::Error, the documented rejection of bad input; any other
/// exception propagates out of LLVMFuzzerTestOneInput and aborts the run.
template <class F>
void ExpectOnlyMimuErrors(F&& read) {
  try {
    read();
  } catch (const Error&) {
  }
}

}  // namespace mimu::fuzz

#endif  // MIMU_FUZZ_FUZZ_INPUT_H_
