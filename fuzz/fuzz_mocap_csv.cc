// libFuzzer target: the mocap CSV reader (io::ReadMocapCsv).
#include <cstdint>

#include "core/io/csv.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = mimu::fuzz::WriteInput(data, size, ".csv");
  mimu::fuzz::ExpectOnlyMimuErrors([&] { mimu::io::ReadMocapCsv(path); });
  return 0;
}
