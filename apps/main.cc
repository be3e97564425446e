// The `mimu` command: a thin shell over the library. One subcommand per file (apps/commands.h).
#include <CLI/CLI.hpp>
#include <iostream>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "apps/commands.h"
#include "core/error.h"
#include "core/io/csv.h"

namespace {

/// glibc's allocator hands the freed top of the heap back to the kernel (above 128 KB by
/// default), and the next allocation faults the pages in again. A command runs once and exits,
/// and `mimu smooth` frees and rebuilds a Ceres problem of ~10^5 small objects between its
/// solves: keeping freed memory for reuse took trial 07's page faults from 22 900 to 13 500
/// and its wall time down ~25 ms, at the same peak RSS (docs/tuning.md). Large blocks are still
/// mmapped and returned (the default M_MMAP_THRESHOLD is kept).
void KeepFreedHeapForReuse() {
#ifdef __GLIBC__
  mallopt(M_TRIM_THRESHOLD, 1 << 30);  // bytes of free heap top kept before trimming
  mallopt(M_TOP_PAD, 64 << 20);        // bytes the heap grows by beyond a request
#endif
}

}  // namespace

int main(int argc, char** argv) {
  KeepFreedHeapForReuse();
  CLI::App app{"mimukit: offline calibration and smoothing for magnetic-inertial sensors"};
  app.set_version_flag("--version", std::string("mimu ") + MIMU_VERSION);
  app.require_subcommand(1);
  for (const auto& entry : mimu::apps::CommandRegistry()) entry.second(app);
  try {
    // Every output of the subcommand is staged and renamed into place only when it succeeds:
    // a failure (an exception below) leaves no output, partial or stale-mixed, behind.
    mimu::io::OutputTransaction outputs;
    app.parse(argc, argv);
    outputs.Commit();
  } catch (const CLI::ParseError& e) {
    // --help and --version print and succeed; a usage error is one line and exit code 2.
    if (e.get_exit_code() == 0) return app.exit(e);
    std::cerr << "mimu: error: " << e.what() << " (see mimu --help)\n";
    return e.get_exit_code() > 0 ? e.get_exit_code() : 2;
  } catch (const mimu::Error& e) {
    std::cerr << "mimu: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "mimu: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
