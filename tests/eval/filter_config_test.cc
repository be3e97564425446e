// The JSON edge of the filters (eval/filter_config.h): a method name and a params object to a
// typed FilterConfig and back, with "preset" and "init_average_s" read here and every error
// naming the key path.
#include "eval/filter_config.h"

#include <gtest/gtest.h>

#include <string>
#include <variant>

#include "core/error.h"
#include "tests/core/expect_error.h"

namespace mimu::eval {
namespace {

using filters::DefaultFilterConfig;
using filters::FilterConfig;
using filters::FilterMethod;
using filters::FilterPreset;
using mimu::testing::ExpectErrorContains;
using Json = nlohmann::json;

/// Every method name.
std::vector<std::string> Names() { return filters::FilterMethodNames(filters::FilterMethods()); }

TEST(FilterConfigFromJson, EmptyOrNullIsThePaperDefault) {
  for (const std::string& name : Names()) {
    const FilterConfig expected = DefaultFilterConfig(filters::ParseFilterMethod(name));
    for (const Json& j : {Json(), Json::object(), Json{{"preset", "paper"}}}) {
      const FilterConfig c = FilterConfigFromJson(name, j);
      EXPECT_EQ(c.method, expected.method) << name;
      EXPECT_EQ(FilterConfigToJson(c), FilterConfigToJson(expected)) << name << " " << j;
    }
  }
}

TEST(FilterConfigFromJson, BroadPresetThenOverrides) {
  for (const std::string& name : Names()) {
    const FilterMethod m = filters::ParseFilterMethod(name);
    const FilterConfig broad = FilterConfigFromJson(name, {{"preset", "broad"}});
    EXPECT_EQ(FilterConfigToJson(broad),
              FilterConfigToJson(DefaultFilterConfig(m, FilterPreset::kBroad)))
        << name;
    EXPECT_NE(FilterConfigToJson(broad), FilterConfigToJson(DefaultFilterConfig(m))) << name;
    // A key on top of the preset changes that field only.
    const FilterConfig c = FilterConfigFromJson(
        name, {{"preset", "broad"}, {"mag_rejection", {{"dwell_s", 0.5}}}, {"init_average_s", 0}});
    Json expected = FilterConfigToJson(broad);
    expected["mag_rejection"]["dwell_s"] = 0.5;
    expected["init_average_s"] = 0.0;
    EXPECT_EQ(FilterConfigToJson(c), expected) << name;
    EXPECT_EQ(c.init_average_s, 0.0);
  }
  const FilterConfig gda = FilterConfigFromJson("gda", {{"preset", "broad"}, {"beta", 0.2}});
  EXPECT_EQ(std::get<filters::GdaParams>(gda.params).beta, 0.2);
  EXPECT_TRUE(std::get<filters::GdaParams>(gda.params).mag_rejection.enabled);  // from "broad"
}

TEST(FilterConfigFromJson, SixAxisIecfIgnoresTheMagnetometerUnlessAsked) {
  using filters::IecfParams;
  EXPECT_TRUE(std::get<IecfParams>(FilterConfigFromJson("iecf", {}).params).use_magnetometer);
  EXPECT_FALSE(std::get<IecfParams>(FilterConfigFromJson("iecf6", {}).params).use_magnetometer);
  EXPECT_FALSE(std::get<IecfParams>(FilterConfigFromJson("iecf6", {{"preset", "broad"}}).params)
                   .use_magnetometer);
  EXPECT_TRUE(
      std::get<IecfParams>(FilterConfigFromJson("iecf6", {{"use_magnetometer", true}}).params)
          .use_magnetometer);
  EXPECT_EQ(FilterConfigFromJson("iecf6", {}).method, FilterMethod::kIecf6);
}

TEST(FilterConfigFromJson, WrittenConfigsReadBack) {
  for (const std::string& name : Names()) {
    for (FilterPreset preset : {FilterPreset::kPaper, FilterPreset::kBroad}) {
      FilterConfig c = DefaultFilterConfig(filters::ParseFilterMethod(name), preset);
      c.init_average_s = 2.5;
      const Json j = FilterConfigToJson(c);
      EXPECT_FALSE(j.contains("preset"));
      EXPECT_EQ(j.at("init_average_s"), 2.5);
      const FilterConfig back = FilterConfigFromJson(name, Json::parse(j.dump()));
      EXPECT_EQ(back.method, c.method);
      EXPECT_EQ(back.init_average_s, 2.5);
      EXPECT_EQ(FilterConfigToJson(back), j) << name;
    }
  }
}

TEST(FilterConfigFromJson, ErrorsNameTheMethodAndTheKeyPath) {
  ExpectErrorContains([] { FilterConfigFromJson("kalman", {}); },
                      {"unknown filter method 'kalman' (known: gda, iecf, iecf6, dlkf, ekf, "
                       "mahony)"});
  for (const std::string& name : Names()) {
    SCOPED_TRACE(name);
    const std::string where = "filter '" + name + "' params";
    const auto read = [&name](const Json& j) { FilterConfigFromJson(name, j); };
    ExpectErrorContains(
        [&] {
          read({{"no_such_key", 1.0}});
        },
        {where + ": unknown key 'no_such_key'"});
    ExpectErrorContains(
        [&] {
          read({{"bias_lowpass", {{"cutof_hz", 1.0}}}});
        },
        {where + ".bias_lowpass: unknown key 'cutof_hz'"});
    ExpectErrorContains(
        [&] {
          read({{"preset", "no_such_preset"}});
        },
        {where + ": key 'preset' must be one of \"paper\", \"broad\"", "\"no_such_preset\""});
    ExpectErrorContains(
        [&] {
          read({{"bias_lowpass", 1.0}});
        },
        {where + ".bias_lowpass: must be a JSON object"});
    ExpectErrorContains(
        [&] {
          read({{"init_average_s", -1.0}});
        },
        {where + ": key 'init_average_s' must be a number >= 0"});
    ExpectErrorContains(
        [&] {
          read({{"init_average_s", "long"}});
        },
        {where + ": key 'init_average_s' must be a number"});
    ExpectErrorContains([&] { read(Json::array({1, 2})); }, {where + ": must be a JSON object"});
    // A null sub-object means "not given", as in the simulator's and smoother's params.
    EXPECT_NO_THROW(read({{"bias_lowpass", nullptr}}));
  }
}

}  // namespace
}  // namespace mimu::eval
