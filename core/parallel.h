// A parallel loop over independent jobs (BROAD trials, paper test seeds): the results go to
// per-index slots, so the numbers do not depend on how many threads ran them.
#ifndef MIMU_CORE_PARALLEL_H_
#define MIMU_CORE_PARALLEL_H_

#include <algorithm>
#include <atomic>
#include <exception>
#include <functional>
#include <thread>
#include <vector>

namespace mimu {

/// Runs fn(i) once for every i in [0, n), on up to `jobs` threads (jobs <= 1: in order on the
/// calling thread). Indices are handed out in increasing order. When calls throw, the others
/// still finish and the exception of the lowest index is rethrown.
inline void ParallelFor(int n, int jobs, const std::function<void(int)>& fn) {
  if (n <= 0) return;
  const int threads = std::min(std::max(jobs, 1), n);
  std::vector<std::exception_ptr> errors(static_cast<size_t>(n));
  std::atomic<int> next{0};
  auto worker = [&] {
    for (int i = next++; i < n; i = next++) {
      try {
        fn(i);
      } catch (...) {
        errors[static_cast<size_t>(i)] = std::current_exception();
      }
    }
  };
  if (threads == 1) {
    worker();
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
    for (std::thread& th : pool) th.join();
  }
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

}  // namespace mimu

#endif  // MIMU_CORE_PARALLEL_H_
