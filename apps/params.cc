// mimu params: every parameter key of an estimator, the calibration tool or the simulator with its
// default and allowed values, from the same field list that reads the params JSON (core/params.h),
// so the listing cannot drift from what is read.
#include <algorithm>
#include <iomanip>
#include <iostream>
#include <string>
#include <variant>
#include <vector>

#include "apps/commands.h"
#include "calib/alignment.h"
#include "calib/calibrate.h"
#include "core/error.h"
#include "core/params_json.h"
#include "eval/filter_config.h"
#include "filters/filter.h"
#include "sim/scenario_id.h"
#include "sim/scenarios.h"
#include "smoother/smoother.h"

namespace mimu::apps {
namespace {

struct ParamsOptions {
  std::string name;
  std::string preset = "paper";
  std::string scenario = "A";
  bool json = false;
};

void Print(const std::vector<io::ParamDoc>& rows) {
  size_t width = 0, value_width = 0;
  for (const auto& r : rows) {
    width = std::max(width, r.path.size());
    value_width = std::max(value_width, r.value.size());
  }
  for (const auto& r : rows) {
    std::cout << std::left << std::setw(static_cast<int>(width) + 2) << r.path
              << std::setw(static_cast<int>(value_width) + 2) << r.value << r.allowed << "\n";
  }
}

template <class P>
void Show(const P& defaults, bool json) {
  if (json) {
    std::cout << io::WriteParams(defaults).dump(2) << "\n";
  } else {
    Print(io::DescribeParams(defaults));
  }
}

/// A filter's keys (eval/filter_config.h) on the chosen preset's defaults.
void ShowFilter(const ParamsOptions& o) {
  const auto& presets = eval::FilterPresetChoices();
  const auto it = std::find_if(presets.begin(), presets.end(),
                               [&o](const auto& c) { return o.preset == c.first; });
  if (it == presets.end()) throw Error("mimu params: --preset must be paper or broad");
  const filters::FilterPreset preset = it->second;
  const filters::FilterConfig config =
      filters::DefaultFilterConfig(filters::ParseFilterMethod(o.name), preset);
  if (o.json) {
    std::cout << eval::FilterConfigToJson(config).dump(2) << "\n";
    return;
  }
  Print(eval::DescribeFilterParams(config.method, preset));
}

void Run(const ParamsOptions& o) {
  if (o.name == "smoother") return Show(smoother::SmootherParams(), o.json);
  if (o.name == "calibrate") return Show(calib::CalibrateParams(), o.json);
  if (o.name == "align") return Show(calib::AlignmentParams(), o.json);
  if (o.name == "simulate") {
    return Show(sim::DefaultSimParams(sim::ParseScenario(o.scenario)), o.json);
  }
  if (filters::FindFilterMethod(o.name)) return ShowFilter(o);
  std::string known = "smoother, calibrate, align, simulate";
  for (const std::string& m : filters::FilterMethodNames(filters::FilterMethods())) {
    known += ", " + m;
  }
  throw Error("mimu params: unknown name '" + o.name + "' (known: " + known + ")");
}

void Register(CLI::App& app) {
  auto opts = std::make_shared<ParamsOptions>();
  CLI::App* cmd = app.add_subcommand(
      "params",
      "List the parameter keys (JSON paths) of an estimator or the simulator, with "
      "defaults and allowed values");
  cmd->add_option("name", opts->name,
                  "smoother, calibrate, align, a filter method (gda, iecf, ...), or simulate")
      ->required();
  cmd->add_option("--preset", opts->preset, "filter preset whose defaults are shown (paper)");
  cmd->add_option("--scenario", opts->scenario, "scenario whose defaults are shown (A)");
  cmd->add_flag("--json", opts->json, "print the defaults as a params JSON document instead");
  cmd->callback([opts]() { Run(*opts); });
}

const CommandRegistrar kRegistrar("params", &Register);

}  // namespace
}  // namespace mimu::apps
