// mimu params: every parameter key of an estimator with its default and allowed values, from
// the same field list that reads the params JSON (core/params.h), so it cannot drift from it.
#include <iomanip>
#include <iostream>
#include <string>
#include <vector>

#include "apps/commands.h"
#include "calib/calibrate.h"
#include "core/error.h"
#include "core/params_json.h"
#include "smoother/smoother.h"

namespace mimu::apps {
namespace {

struct ParamsOptions {
  std::string estimator;
  bool json = false;
};

void Print(const std::vector<io::ParamDoc>& rows) {
  size_t width = 0;
  for (const auto& r : rows) width = std::max(width, r.path.size());
  for (const auto& r : rows) {
    std::cout << std::left << std::setw(static_cast<int>(width) + 2) << r.path << std::setw(14)
              << r.value << r.allowed << "\n";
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

void Run(const ParamsOptions& o) {
  if (o.estimator == "smoother") return Show(smoother::SmootherParams(), o.json);
  if (o.estimator == "calibrate") return Show(calib::CalibrateParams(), o.json);
  throw Error("mimu params: unknown estimator '" + o.estimator + "' (known: smoother, calibrate)");
}

void Register(CLI::App& app) {
  auto opts = std::make_shared<ParamsOptions>();
  CLI::App* cmd = app.add_subcommand(
      "params", "List an estimator's parameter keys (JSON paths) with defaults and ranges");
  cmd->add_option("estimator", opts->estimator, "smoother or calibrate")->required();
  cmd->add_flag("--json", opts->json, "print the defaults as a params JSON document instead");
  cmd->callback([opts]() { Run(*opts); });
}

const CommandRegistrar kRegistrar("params", &Register);

}  // namespace
}  // namespace mimu::apps
