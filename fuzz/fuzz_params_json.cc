// libFuzzer target: a --params JSON file read by every strict params reader of the CLI: the
// smoother's, each filter's (eval::FilterConfigFromJson), calibrate's and align's. One input
// exercises all of them, since they share the reader (core/params_json.h) and a file written
// for one is a plausible mistake for another.
#include <cstdint>

#include "calib/alignment.h"
#include "calib/calibrate.h"
#include "core/io/json_io.h"
#include "core/params_json.h"
#include "eval/filter_config.h"
#include "filters/filter.h"
#include "fuzz/fuzz_input.h"
#include "smoother/smoother.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace io = mimu::io;
  const std::string& path = mimu::fuzz::WriteInput(data, size, ".json");
  io::Json j;
  try {
    j = io::ReadJsonFile(path);
  } catch (const mimu::Error&) {
    return 0;
  }
  mimu::fuzz::ExpectOnlyMimuErrors(
      [&] { io::ParamsFromJson<mimu::smoother::SmootherParams>(j, "smoother params"); });
  mimu::fuzz::ExpectOnlyMimuErrors(
      [&] { io::ParamsFromJson<mimu::calib::CalibrateParams>(j, "calibrate params"); });
  mimu::fuzz::ExpectOnlyMimuErrors(
      [&] { io::ParamsFromJson<mimu::calib::AlignmentParams>(j, "align params"); });
  for (const mimu::filters::FilterMethod m : mimu::filters::FilterMethods()) {
    mimu::fuzz::ExpectOnlyMimuErrors([&] {
      const mimu::filters::FilterConfig c =
          mimu::eval::FilterConfigFromJson(mimu::filters::FilterMethodName(m), j);
      mimu::eval::FilterConfigToJson(c);
    });
  }
  return 0;
}
