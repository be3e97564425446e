// libFuzzer target: the BROAD .mat reader (io::ReadBroadMat and the IMU-only ReadBroadImu).
// matio reads from a file, so the input is written to a temporary .mat file first.
#include <cstdint>

#include "core/io/broad_mat.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = mimu::fuzz::WriteInput(data, size, ".mat");
  mimu::fuzz::ExpectOnlyMimuErrors([&] { mimu::io::ReadBroadMat(path); });
  mimu::fuzz::ExpectOnlyMimuErrors([&] { mimu::io::ReadBroadImu(path); });
  return 0;
}
