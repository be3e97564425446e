// SmootherParams (smoother/params.h): every key of the tree round-trips through JSON and
// changes only its own member, unknown keys and bad values are errors naming the key path,
// and values set in code get the same range checks (Validate, called by Smooth()).
#include <gtest/gtest.h>

#include <string>

#include "core/error.h"
#include "core/params_json.h"
#include "smoother/smoother.h"
#include "tests/params_check.h"

namespace mimu::smoother {
namespace {

constexpr char kWhere[] = "params.json: smoother params";

SmootherParams Read(const io::Json& j) { return io::ParamsFromJson<SmootherParams>(j, kWhere); }

/// The message of the mimu::Error reading `j` throws, or "" (and a failure) when it does not.
std::string ReadError(const io::Json& j) {
  try {
    Read(j);
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no mimu::Error for " << j.dump();
  return "";
}

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

/// Every leaf changed to a valid non-default value; enums and optionals (null by default) by
/// hand.
io::Json AllChanged() {
  return testing::AllLeavesChanged(SmootherParams(),
                                   {{"magnetometer.mode", "full"},
                                    {"magnetometer.hard_iron.policy", "auto_coverage"},
                                    {"magnetometer.delay.fixed_s", -0.0123},
                                    {"magnetometer.reference.source", "window"},
                                    {"magnetometer.self_calibration.mode", "off"},
                                    {"magnetometer.reference.field_magnitude", 48.1},
                                    {"magnetometer.reference.dip_deg", 61.2},
                                    {"gyroscope.scale_prior_sigma", 0.003},
                                    {"accelerometer.bias_prior_sigma", 0.083},
                                    {"init_filter", "ekf"}});
}

TEST(SmootherParamsTest, EveryKeyRoundTripsAndChangesAlone) {
  testing::ExpectEveryKeyRoundTrips<SmootherParams>(AllChanged(), kWhere);
}

TEST(SmootherParamsTest, UnknownKeyIsAnErrorNamingItsPathAtEveryLevel) {
  testing::ExpectUnknownKeysRejected<SmootherParams>(kWhere);
  testing::ExpectNoDuplicateKeys(SmootherParams());
}

TEST(SmootherParamsTest, KeysReachTheirMembers) {
  const SmootherParams p = Read(AllChanged());
  EXPECT_EQ(p.magnetometer.mode, MagMode::kFull);
  EXPECT_EQ(p.magnetometer.hard_iron.policy, HardIronPolicy::kAutoCoverage);
  EXPECT_EQ(p.magnetometer.delay.fixed_s, -0.0123);
  EXPECT_EQ(p.magnetometer.reference.dip_deg, 61.2);
  EXPECT_EQ(p.magnetometer.reference.source, ReferenceSource::kWindow);
  EXPECT_EQ(p.magnetometer.self_calibration.mode, SelfCalibrationMode::kOff);
  EXPECT_EQ(p.init_filter, filters::FilterMethod::kEkf);
  // A stage's own struct is the leaf: the rest detector's parameters are read into it.
  const SmootherParams d;
  EXPECT_NE(p.rest.detection.gyr_norm_max_rad_s, d.rest.detection.gyr_norm_max_rad_s);
  EXPECT_NE(p.magnetometer.disturbance.hysteresis, d.magnetometer.disturbance.hysteresis);
  EXPECT_NE(p.noise.gyr_noise_density, d.noise.gyr_noise_density);
}

TEST(SmootherParamsTest, DefaultsAndEmptyInput) {
  const io::Json defaults = io::WriteParams(SmootherParams());
  EXPECT_EQ(io::WriteParams(Read(nullptr)), defaults);
  EXPECT_EQ(io::WriteParams(Read(io::Json::object())), defaults);
  EXPECT_EQ(SmootherParams().magnetometer.mode, MagMode::kHeadingOnly);
  EXPECT_EQ(SmootherParams().magnetometer.hard_iron.policy, HardIronPolicy::kOff);
  // "Estimate it" is an empty optional, written as null, never a magic 0: a dip of 0 can be
  // given.
  EXPECT_TRUE(defaults["magnetometer"]["reference"]["dip_deg"].is_null());
  EXPECT_EQ(
      Read({{"magnetometer", {{"reference", {{"dip_deg", 0.0}}}}}}).magnetometer.reference.dip_deg,
      0.0);
  EXPECT_FALSE(Read({{"magnetometer", {{"delay", {{"fixed_s", nullptr}}}}}})
                   .magnetometer.delay.fixed_s.has_value());
  // An integer where a number is expected is fine.
  EXPECT_EQ(Read({{"knot_rate_hz", 50}}).knot_rate_hz, 50.0);
}

TEST(SmootherParamsTest, WrongTypeIsAnErrorNamingTheKeyPath) {
  const std::pair<io::Json, std::string> cases[] = {
      {{{"knot_rate_hz", "fast"}}, "smoother params: key 'knot_rate_hz'"},
      {{{"solver", {{"max_iterations", 2.5}}}}, "smoother params.solver: key 'max_iterations'"},
      {{{"solver", {{"num_threads", "2"}}}}, "smoother params.solver: key 'num_threads'"},
      {{{"rest", {{"enabled", 1}}}}, "smoother params.rest: key 'enabled'"},
      {{{"init_filter", 3}}, "smoother params: key 'init_filter'"},
      {{{"magnetometer", {{"noise_rel", nullptr}}}}, "smoother params.magnetometer: key "},
      {{{"magnetometer", {{"reference", {{"dip_deg", {1, 2}}}}}}},
       "smoother params.magnetometer.reference: key 'dip_deg'"},
      {{{"compute_covariance", 0}}, "smoother params: key 'compute_covariance'"},
      {{{"magnetometer", 3}}, "smoother params.magnetometer: must be a JSON object"},
      {{{"magnetometer", {{"mode", "vertical"}}}}, "smoother params.magnetometer: key 'mode'"},
      {{{"magnetometer", {{"hard_iron", {{"policy", true}}}}}},
       "smoother params.magnetometer.hard_iron: key 'policy'"},
  };
  for (const auto& [j, part] : cases) {
    const std::string msg = ReadError(j);
    EXPECT_TRUE(Contains(msg, part)) << j.dump() << " -> " << msg;
    EXPECT_TRUE(Contains(msg, "params.json")) << msg;
  }
  EXPECT_TRUE(Contains(ReadError(io::Json::array({1, 2})), "params.json")) << "non-object";
}

/// Out-of-range values, each with the key path and the range its message must name. Several
/// were once accepted: loss scales of 0 reached Ceres' loss constructors, a magnitude threshold
/// of 0 made every detector score inf (all knots rejected: silently 6-axis), a hysteresis
/// outside (0, 1] broke the detector's state machine, 0 detection iterations solved nothing
/// before detection, and one positivity message named no key.
const std::pair<io::Json, std::string> kOutOfRange[] = {
    {{{"knot_rate_hz", 0}}, "smoother params: key 'knot_rate_hz' must be a positive number"},
    {{{"bias_segment_s", -1}}, "key 'bias_segment_s' must be a positive number"},
    {{{"noise", {{"gyr_noise_density", 0}}}}, "params.noise: key 'gyr_noise_density'"},
    {{{"gyroscope", {{"bias_random_walk", 0}}}}, "params.gyroscope: key 'bias_random_walk'"},
    {{{"gyroscope", {{"scale_prior_sigma", 0}}}}, "params.gyroscope: key 'scale_prior_sigma'"},
    {{{"velocity", {{"huber", -1.0}}}}, "params.velocity: key 'huber' must be a positive"},
    {{{"magnetometer", {{"cauchy", 0.0}}}}, "params.magnetometer: key 'cauchy'"},
    {{{"magnetometer", {{"disturbance", {{"norm_threshold_rel", 0}}}}}},
     "params.magnetometer.disturbance: key 'norm_threshold_rel'"},
    {{{"magnetometer", {{"disturbance", {{"hysteresis", 1.5}}}}}},
     "key 'hysteresis' must be in (0, 1]"},
    {{{"magnetometer", {{"disturbance", {{"hysteresis", 0}}}}}},
     "key 'hysteresis' must be in (0, 1]"},
    {{{"magnetometer", {{"reference", {{"dip_deg", 95}}}}}}, "key 'dip_deg' must be in (-90, 90)"},
    {{{"magnetometer", {{"delay", {{"fixed_s", 2}}}}}}, "key 'fixed_s' must be in [-1, 1]"},
    {{{"magnetometer", {{"hard_iron", {{"prior_rel", 0}}}}}}, "hard_iron: key 'prior_rel'"},
    {{{"rest", {{"detection", {{"gyr_norm_max_rad_s", 0}}}}}},
     "params.rest.detection: key 'gyr_norm_max_rad_s'"},
    {{{"rest", {{"sigma", 0}}}}, "params.rest: key 'sigma'"},
    {{{"gyroscope", {{"bias_prior_sigma", 0}}}}, "params.gyroscope: key 'bias_prior_sigma'"},
    {{{"noise", {{"acc_noise_density", -1}}}}, "params.noise: key 'acc_noise_density'"},
    {{{"velocity", {{"sigma", 0}}}}, "params.velocity: key 'sigma'"},
    {{{"velocity", {{"corr_time_s", 0}}}}, "params.velocity: key 'corr_time_s'"},
    {{{"magnetometer", {{"noise_rel", 0}}}}, "params.magnetometer: key 'noise_rel'"},
    {{{"magnetometer", {{"disturbance", {{"dip_threshold_deg", 0}}}}}},
     "disturbance: key 'dip_threshold_deg'"},
    {{{"magnetometer", {{"disturbance", {{"heading_threshold_deg", -5}}}}}},
     "disturbance: key 'heading_threshold_deg'"},
    {{{"solver", {{"max_iterations", 0}}}}, "key 'max_iterations' must be an integer >= 1"},
    {{{"solver", {{"outer_iterations", 0}}}}, "key 'outer_iterations' must be an integer >= 1"},
    {{{"solver", {{"detection_iterations", 0}}}}, "key 'detection_iterations'"},
    {{{"solver", {{"num_threads", -1}}}}, "key 'num_threads' must be an integer >= 1"},
};

TEST(SmootherParamsTest, OutOfRangeIsAnErrorNamingTheKeyPathAndRange) {
  for (const auto& [j, part] : kOutOfRange) {
    const std::string msg = ReadError(j);
    EXPECT_TRUE(Contains(msg, part)) << j.dump() << " -> " << msg;
  }
}

TEST(SmootherParamsTest, ValuesSetInCodeGetTheSameRangeErrors) {
  // Validate() walks the same field list: the value read from JSON would fail with the same
  // key path and range.
  SmootherParams p;
  p.magnetometer.disturbance.hysteresis = 1.5;
  try {
    p.Validate("Smooth()");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_TRUE(Contains(e.what(),
                         "Smooth(): smoother params.magnetometer.disturbance: key "
                         "'hysteresis' must be in (0, 1]"))
        << e.what();
  }
  p = SmootherParams();
  p.accelerometer.bias_prior_sigma = 0.0;  // set: must be positive
  EXPECT_THROW(p.Validate("Smooth()"), Error);
  p.accelerometer.bias_prior_sigma.reset();  // not set: not estimated, nothing to check
  EXPECT_NO_THROW(p.Validate("Smooth()"));
  EXPECT_NO_THROW(SmootherParams().Validate("Smooth()"));
}

TEST(SmootherParamsTest, DescribeListsEveryKeyWithItsDefaultAndRange) {
  const std::vector<io::ParamDoc> rows = io::DescribeParams(SmootherParams());
  std::vector<std::string> leaves;
  testing::CollectLeaves(io::WriteParams(SmootherParams()), "", &leaves);
  ASSERT_EQ(rows.size(), leaves.size());
  bool found = false;
  for (const io::ParamDoc& r : rows) {
    if (r.path != "magnetometer.disturbance.hysteresis") continue;
    found = true;
    EXPECT_EQ(r.value, "0.6");
    EXPECT_EQ(r.allowed, "in (0, 1]");
  }
  EXPECT_TRUE(found);
}

}  // namespace
}  // namespace mimu::smoother
