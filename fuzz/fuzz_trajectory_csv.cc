// libFuzzer target: the trajectory / reference CSV reader (io::ReadTrajectoryCsv), which
// `mimu score` and `mimu align --trajectory` use, and the generic table reader under it.
#include <cstdint>

#include "core/io/csv.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = mimu::fuzz::WriteInput(data, size, ".csv");
  mimu::fuzz::ExpectOnlyMimuErrors([&] { mimu::io::ReadTrajectoryCsv(path); });
  return 0;
}
