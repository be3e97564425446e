// libFuzzer target: an alignment JSON file as `mimu score --alignment` reads it
// (io::ReadJsonFile + io::AlignmentFromJson).
#include <cstdint>

#include "core/io/json_io.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = mimu::fuzz::WriteInput(data, size, ".json");
  mimu::fuzz::ExpectOnlyMimuErrors(
      [&] { mimu::io::AlignmentFromJson(mimu::io::ReadJsonFile(path), path); });
  return 0;
}
