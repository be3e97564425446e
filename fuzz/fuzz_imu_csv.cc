// libFuzzer target: the IMU CSV reader (io::ReadImuCsv) followed by the plausibility checks the
// CLI runs on every log it reads and its file (CheckImuFile).
#include <cstdint>

#include "core/imu_checks.h"
#include "core/io/csv.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = mimu::fuzz::WriteInput(data, size, ".csv");
  mimu::fuzz::ExpectOnlyMimuErrors([&] {
    const mimu::ImuLog log = mimu::io::ReadImuCsv(path);
    mimu::CheckImuFile(log, path);
  });
  return 0;
}
