// The calibration tool's params tree (calib::CalibrateParams): every key round-trips through
// JSON and changes only itself, unknown keys and out-of-range values are errors naming the key.
#include <gtest/gtest.h>

#include "calib/calibrate.h"
#include "core/error.h"
#include "core/params_json.h"
#include "tests/params_check.h"

namespace mimu::calib {
namespace {

TEST(CalibrateParamsTest, EveryKeyRoundTrips) {
  // The coverage minima are bounded by 1/3 (uniform coverage); 1.5x their defaults stays below.
  // The segments' spread ratio and false-alarm probability are at most 1.
  const io::Json changed = testing::AllLeavesChanged(
      CalibrateParams(), {{"magnetometer.min_coverage_symmetric", 0.15},
                          {"magnetometer.min_second_axis", 0.02},
                          {"hard_iron_segments.max_spread_ratio", 0.9},
                          {"hard_iron_segments.false_alarm_probability", 0.01}});
  testing::ExpectEveryKeyRoundTrips<CalibrateParams>(changed, "calibrate params");
}

TEST(CalibrateParamsTest, UnknownKeyIsAnErrorNamingItsPathAtEveryLevel) {
  testing::ExpectUnknownKeysRejected<CalibrateParams>("calibrate params");
}

TEST(CalibrateParamsTest, OutOfRangeIsAnErrorNamingTheKeyPath) {
  try {
    io::ParamsFromJson<CalibrateParams>(
        io::Json::parse(R"({"magnetometer": {"min_coverage_identity": 0.5}})"), "p");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("min_coverage_identity"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mimu::calib
