// Shared test helpers: where the BROAD data lives, temporary directories.
#ifndef MIMU_TESTS_TEST_UTIL_H_
#define MIMU_TESTS_TEST_UTIL_H_

#include <unistd.h>

#include <filesystem>
#include <string>

#include "eval/data_paths.h"

namespace mimu::testing {

/// The BROAD recordings directory, eval::DefaultBroadDir() ($MIMU_BROAD_DIR, else the
/// build-time default). Tests that need it GTEST_SKIP when it is absent.
inline std::string BroadDir() { return eval::DefaultBroadDir(); }

/// Path of one BROAD trial file, e.g. BroadTrialPath("07_undisturbed_fast_rotation_B").
inline std::string BroadTrialPath(const std::string& stem) {
  return BroadDir() + "/" + stem + ".mat";
}

inline bool BroadAvailable(const std::string& stem) {
  return std::filesystem::exists(BroadTrialPath(stem));
}

/// A fresh, empty directory under the system temp dir, unique per call and process.
inline std::string MakeTempDir(const std::string& tag) {
  static int counter = 0;
  const auto dir =
      std::filesystem::temp_directory_path() /
      ("mimu_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

}  // namespace mimu::testing

#define MIMU_SKIP_WITHOUT_BROAD(stem)                                                           \
  do {                                                                                          \
    if (!::mimu::testing::BroadAvailable(stem))                                                 \
      GTEST_SKIP() << "BROAD trial " << stem << " not found in " << ::mimu::testing::BroadDir() \
                   << " (set MIMU_BROAD_DIR)";                                                  \
  } while (0)

#endif  // MIMU_TESTS_TEST_UTIL_H_
