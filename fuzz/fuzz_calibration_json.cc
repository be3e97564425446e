// libFuzzer target: a calibration JSON file as `--calibration` reads it (io::ReadJsonFile +
// io::CalibrationFromJson), then applied to a small log as filter/smooth do.
#include <cstdint>

#include "core/io/json_io.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = mimu::fuzz::WriteInput(data, size, ".json");
  mimu::fuzz::ExpectOnlyMimuErrors([&] {
    const mimu::Calibration c = mimu::io::CalibrationFromJson(mimu::io::ReadJsonFile(path), path);
    mimu::ImuLog log;
    log.t = mimu::VecX::LinSpaced(4, 0.0, 0.03);
    log.gyr = mimu::MatX3::Constant(4, 3, 0.1);
    log.acc = mimu::MatX3::Constant(4, 3, 5.0);
    log.mag = mimu::MatX3::Constant(4, 3, 20.0);
    c.Apply(log);
  });
  return 0;
}
