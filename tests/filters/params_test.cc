// The filters' params field lists (each Params struct's Visit(), core/params_json.h) and the
// typed configs: every key of every filter is defined once, in its Visit(); writing and reading
// the JSON it defines gives the same values back for every method and preset, an unknown key is
// an error naming its key path, and the method name table maps both ways.
#include <gtest/gtest.h>

#include <optional>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "core/error.h"
#include "core/params_json.h"
#include "filters/filter.h"
#include "tests/core/expect_error.h"
#include "tests/params_check.h"

namespace mimu::filters {
namespace {

using io::Json;
using mimu::testing::ExpectErrorContains;

/// Moves every field of a Visit() list to a value different from the one it has, inside the
/// field's range, so that a round trip that dropped any key would show it.
class Perturb {
 public:
  void operator()(const char*, double* x) { *x += 0.25; }
  void operator()(const char*, bool* x) { *x = !*x; }
  void operator()(const char*, Vec3* x) { *x += Vec3(0.125, -0.5, 2.0); }
  void operator()(const char*, std::optional<double>* x) { *x = x->has_value() ? **x + 1.0 : 12.5; }
  /// Unset: a value inside the range; set: moved as a plain number.
  void operator()(const char* key, std::optional<double>* x, const io::Range& r) {
    if (!x->has_value()) {
      *x = std::isinf(r.hi) ? (std::isinf(r.lo) ? 0.0 : r.lo) + 12.5 : 0.5 * (r.lo + r.hi);
      return;
    }
    double v = **x;
    (*this)(key, &v, r);
    *x = v;
  }
  /// Unbounded above: up by 0.25; bounded: the midpoint, or the lower end when already there.
  void operator()(const char*, double* x, const io::Range& r) {
    if (std::isinf(r.hi)) {
      *x += 0.25;
    } else {
      *x = *x == 0.5 * (r.lo + r.hi) ? r.lo : 0.5 * (r.lo + r.hi);
    }
  }
  template <class P>
  void Section(const char*, P* p) {
    p->Visit(*this);
  }
};

/// Expects reading `j` onto a copy of `p` to throw a mimu::Error naming `part` (a copy: a read
/// that throws may have changed the fields it read before).
template <class P>
void ExpectReadError(const P& p, const Json& j, const std::string& where, const std::string& part) {
  ExpectErrorContains(
      [&] {
        P copy = p;
        io::ReadParams(j, where, &copy);
      },
      {part});
}

/// Every method with every preset.
std::vector<FilterConfig> EveryConfig() {
  std::vector<FilterConfig> out;
  for (FilterMethod m : FilterMethods()) {
    for (FilterPreset preset : {FilterPreset::kPaper, FilterPreset::kBroad}) {
      out.push_back(DefaultFilterConfig(m, preset));
    }
  }
  return out;
}

/// The number of leaves (non-object values) of a JSON object, recursively.
int CountLeaves(const Json& j) {
  if (!j.is_object()) return 1;
  int n = 0;
  for (const auto& item : j.items()) n += CountLeaves(item.value());
  return n;
}

/// The leaf keys of `a` whose value is the same in `b` (same shape), as "a.b.c" paths.
std::vector<std::string> SameLeaves(const Json& a, const Json& b, const std::string& path = "") {
  std::vector<std::string> same;
  for (const auto& item : a.items()) {
    const std::string key = path + (path.empty() ? "" : ".") + item.key();
    if (item.value().is_object()) {
      for (const std::string& s : SameLeaves(item.value(), b.at(item.key()), key)) {
        same.push_back(s);
      }
    } else if (item.value() == b.at(item.key())) {
      same.push_back(key);
    }
  }
  return same;
}

TEST(FilterParamsTest, EveryPresetRoundTripsThroughJson) {
  for (const FilterConfig& config : EveryConfig()) {
    SCOPED_TRACE(FilterMethodName(config.method));
    std::visit(
        [](const auto& p) {
          using P = std::decay_t<decltype(p)>;
          const Json j = io::WriteParams(p);
          // Read into the paper defaults: the broad preset's values must come from the JSON.
          P back;
          io::ReadParams(Json::parse(j.dump()), "params", &back);
          EXPECT_EQ(io::WriteParams(back), j);
        },
        config.params);
  }
}

TEST(FilterParamsTest, EveryFieldIsWrittenAndRead) {
  // Every field moved off its preset value, written, and read back onto the paper defaults:
  // each key must carry its value both ways, so every leaf differs from the defaults' JSON and
  // the read gives exactly the written JSON.
  for (const FilterConfig& config : EveryConfig()) {
    SCOPED_TRACE(FilterMethodName(config.method));
    std::visit(
        [](auto p) {
          using P = std::decay_t<decltype(p)>;
          const Json preset = io::WriteParams(p);
          Perturb perturb;
          p.Visit(perturb);
          const Json j = io::WriteParams(p);
          EXPECT_TRUE(SameLeaves(j, preset).empty())
              << "not perturbed: " << SameLeaves(j, preset)[0];
          P back;
          io::ReadParams(Json::parse(j.dump()), "params", &back);
          EXPECT_EQ(io::WriteParams(back), j);
          // The shared keys at least: acc_rejection_threshold and the three sub-objects.
          EXPECT_GE(CountLeaves(j), 1 + 5 + 3 + 4);
        },
        config.params);
  }
}

TEST(FilterParamsTest, TypedValuesSurviveTheRoundTrip) {
  // Spot checks in the structs themselves (not only their JSON), one per kind of field.
  EkfParams p = EkfParams::BroadPreset();
  p.initial_bias_rad_s = Vec3(1e-3, -2e-3, 0.5);
  p.mag_reference.dip_deg = 64.25;
  EkfParams back;
  io::ReadParams(Json::parse(io::WriteParams(p).dump()), "params", &back);
  EXPECT_EQ(back.gyr_noise_rad_s, 0.01);
  EXPECT_TRUE(back.mag_rejection.enabled);
  EXPECT_EQ(back.mag_rejection.magnitude_threshold, 0.1);
  EXPECT_FALSE(back.bias_lowpass.enabled);
  EXPECT_EQ(back.initial_bias_rad_s, p.initial_bias_rad_s);
  ASSERT_TRUE(back.mag_reference.dip_deg.has_value());
  EXPECT_EQ(*back.mag_reference.dip_deg, 64.25);
  // An unset dip (estimate it) is written as null and read back as unset.
  back.mag_reference.dip_deg.reset();
  const Json j = io::WriteParams(back);
  EXPECT_TRUE(j.at("mag_reference").at("dip_deg").is_null());
  EkfParams again = p;
  io::ReadParams(j, "params", &again);
  EXPECT_FALSE(again.mag_reference.dip_deg.has_value());
}

TEST(FilterParamsTest, UnknownKeysAndBadRangesNameTheKeyPath) {
  for (const FilterConfig& config : EveryConfig()) {
    const std::string where =
        std::string("filter '") + FilterMethodName(config.method) + "' params";
    SCOPED_TRACE(where);
    std::visit(
        [&where](const auto& p) {
          using P = std::decay_t<decltype(p)>;
          ExpectReadError(p, Json{{"no_such_key", 1.0}}, where,
                          where + ": unknown key 'no_such_key'");
          ExpectReadError(p, Json{{"bias_lowpass", {{"cutof_hz", 1.0}}}}, where,
                          where + ".bias_lowpass: unknown key 'cutof_hz'");
          ExpectReadError(p, Json{{"mag_rejection", {{"dwell_s", -1.0}}}}, where,
                          where + ".mag_rejection: key 'dwell_s' must be a number >= 0");
          ExpectReadError(p, Json{{"acc_rejection_threshold", -0.1}}, where,
                          where + ": key 'acc_rejection_threshold' must be a number >= 0");
          ExpectReadError(p, Json{{"mag_reference", {{"dip_deg", "low"}}}}, where,
                          where + ".mag_reference: key 'dip_deg' must be a number");
          // A null sub-object means "not given", as in the simulator's params.
          P copy = p;
          EXPECT_NO_THROW(io::ReadParams(Json{{"bias_lowpass", nullptr}}, where, &copy));
        },
        config.params);
  }
}

TEST(FilterParamsTest, MethodSpecificRanges) {
  DlkfParams dlkf;
  ExpectReadError(dlkf, Json{{"acc_markov_coeff", 1.0}}, "p",
                  "p: key 'acc_markov_coeff' must be in [0, 1), got 1");
  ExpectReadError(dlkf, Json{{"mag_markov_coeff", -0.1}}, "p",
                  "p: key 'mag_markov_coeff' must be in [0");
  ExpectReadError(dlkf, Json{{"acc_noise_g", 0.0}}, "p",
                  "p: key 'acc_noise_g' must be a number >=");
  EkfParams ekf;
  ExpectReadError(ekf, Json{{"initial_quat_sigma", 0.0}}, "p",
                  "p: key 'initial_quat_sigma' must be a number >=");
  GdaParams gda;
  ExpectReadError(gda, Json{{"beta", -0.1}}, "p", "p: key 'beta' must be a number >= 0");
}

TEST(FilterParamsTest, ValuesSetInCodeGetTheSameRangeErrors) {
  // MakeFilter checks a typed config against the ranges of its field list, as reading does.
  FilterConfig c = DefaultFilterConfig(FilterMethod::kDlkf);
  std::get<DlkfParams>(c.params).acc_markov_coeff = 1.0;
  ExpectErrorContains([&] { MakeFilter(c, 0.01); },
                      {"filter 'dlkf' params: key 'acc_markov_coeff' must be in [0, 1), got 1"});
  c = DefaultFilterConfig(FilterMethod::kGda);
  std::get<GdaParams>(c.params).mag_rejection.dwell_s = -1.0;
  ExpectErrorContains([&] { MakeFilter(c, 0.01); },
                      {"filter 'gda' params.mag_rejection: key 'dwell_s'"});
  for (FilterMethod m : FilterMethods()) {
    for (FilterPreset p : {FilterPreset::kPaper, FilterPreset::kBroad}) {
      EXPECT_NO_THROW(MakeFilter(DefaultFilterConfig(m, p), 0.01)) << FilterMethodName(m);
      std::visit([](const auto& params) { mimu::testing::ExpectNoDuplicateKeys(params); },
                 DefaultFilterConfig(m, p).params);
    }
  }
}

TEST(FilterMethodTest, NamesMapBothWays) {
  const std::vector<std::string> names = FilterMethodNames(FilterMethods());
  EXPECT_EQ(names, (std::vector<std::string>{"gda", "iecf", "iecf6", "dlkf", "ekf", "mahony"}));
  for (FilterMethod m : FilterMethods()) {
    EXPECT_EQ(ParseFilterMethod(FilterMethodName(m)), m);
    EXPECT_EQ(FindFilterMethod(FilterMethodName(m)), m);
  }
  EXPECT_EQ(FilterMethodNames(NineAxisFilterMethods()),
            (std::vector<std::string>{"gda", "iecf", "dlkf", "ekf", "mahony"}));
  EXPECT_FALSE(FindFilterMethod("kalman").has_value());
  EXPECT_FALSE(FindFilterMethod("GDA").has_value());  // names are exact
  ExpectErrorContains([] { ParseFilterMethod("kalman"); },
                      {"unknown filter method 'kalman' (known: gda, iecf, iecf6, dlkf, ekf, "
                       "mahony)"});
}

TEST(FilterConfigTest, DefaultConfigsHoldTheMethodsParams) {
  for (FilterMethod m : FilterMethods()) {
    const FilterConfig c = DefaultFilterConfig(m);
    EXPECT_EQ(c.method, m);
    EXPECT_EQ(c.init_average_s, 1.0);
    EXPECT_NE(MakeFilter(c, 0.01), nullptr);
  }
  // iecf and iecf6 differ only in use_magnetometer (Section 2.4.5).
  IecfParams iecf = std::get<IecfParams>(DefaultFilterConfig(FilterMethod::kIecf).params);
  const IecfParams iecf6 = std::get<IecfParams>(DefaultFilterConfig(FilterMethod::kIecf6).params);
  EXPECT_TRUE(iecf.use_magnetometer);
  EXPECT_FALSE(iecf6.use_magnetometer);
  iecf.use_magnetometer = false;
  EXPECT_EQ(io::WriteParams(iecf), io::WriteParams(iecf6));
  // The broad preset is each filter's BroadPreset().
  const FilterConfig gda_broad = DefaultFilterConfig(FilterMethod::kGda, FilterPreset::kBroad);
  EXPECT_EQ(io::WriteParams(std::get<GdaParams>(gda_broad.params)),
            io::WriteParams(GdaParams::BroadPreset()));
  EXPECT_NE(io::WriteParams(std::get<GdaParams>(gda_broad.params)), io::WriteParams(GdaParams()));
  const FilterConfig iecf6_broad = DefaultFilterConfig(FilterMethod::kIecf6, FilterPreset::kBroad);
  EXPECT_FALSE(std::get<IecfParams>(iecf6_broad.params).use_magnetometer);
  EXPECT_EQ(std::get<IecfParams>(iecf6_broad.params).gain, IecfParams::BroadPreset().gain);
}

TEST(FilterConfigDeathTest, ParamsOfAnotherFilterAreAProgrammerError) {
  FilterConfig c = DefaultFilterConfig(FilterMethod::kMahony);
  c.method = FilterMethod::kGda;  // still holds MahonyParams
  EXPECT_DEATH(MakeFilter(c, 0.01), "holds the params of another filter");
}

}  // namespace
}  // namespace mimu::filters
