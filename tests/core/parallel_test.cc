// core/parallel.h: every index runs once whatever the thread count, and the exception of the
// lowest failing index is the one rethrown after the others finished.
#include "core/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

namespace mimu {
namespace {

TEST(ParallelForTest, EveryIndexOnceOnAnyThreadCount) {
  for (int jobs : {0, 1, 2, 5, 100}) {
    std::vector<std::atomic<int>> hits(37);
    ParallelFor(37, jobs, [&](int i) { ++hits[i]; });
    for (int i = 0; i < 37; ++i) EXPECT_EQ(hits[i].load(), 1) << "jobs " << jobs << " index " << i;
  }
  ParallelFor(0, 2, [](int) { FAIL() << "no index to run"; });
}

TEST(ParallelForTest, RethrowsTheLowestIndexAfterTheOthersFinish) {
  for (int jobs : {1, 3}) {
    std::atomic<int> ran{0};
    try {
      ParallelFor(10, jobs, [&](int i) {
        ++ran;
        if (i == 7 || i == 4) throw std::runtime_error("index " + std::to_string(i));
      });
      FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "index 4");
    }
    EXPECT_EQ(ran.load(), 10);
  }
}

}  // namespace
}  // namespace mimu
