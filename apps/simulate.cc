// mimu simulate: a simulated MIMU + mocap log with exact truth (sim/scenarios.h): the
// standardized tests A–E of Fan, Li, Liu 2018, a hand calibration routine and the mocap
// alignment procedure.
#include <iostream>
#include <memory>
#include <string>

#include "apps/commands.h"
#include "core/error.h"
#include "core/io/json_io.h"
#include "sim/scenario_json.h"
#include "sim/scenarios.h"

namespace mimu::apps {
namespace {

struct SimulateOptions {
  std::string scenario, out_dir, params;
  uint64_t seed = 1;
  double duration_s = -1.0;
};

void Run(const SimulateOptions& o) {
  const io::Json json = o.params.empty() ? io::Json::object() : io::ReadJsonFile(o.params);
  const sim::Scenario scenario = sim::ParseScenario(o.scenario);  // CLI11 checked the name
  sim::SimParams params = sim::DefaultSimParams(scenario);
  sim::SimOutput out;
  try {
    sim::ApplyParamsJson(json, &params);
    out = sim::RunScenario(scenario, o.seed, params, o.duration_s);
  } catch (const Error& e) {
    throw Error((o.params.empty() ? std::string() : o.params + ": ") + e.what());
  }
  sim::WriteScenario(out, o.out_dir);
  const double duration = out.imu.t[out.imu.size() - 1] - out.imu.t[0];
  std::cout << "simulated scenario " << o.scenario << " (seed " << o.seed << "): " << out.imu.size()
            << " IMU samples over " << duration << " s at " << out.params.rate_hz << " Hz, "
            << out.mocap.size() << " mocap frames, " << out.events.size()
            << " disturbance episode(s) -> " << o.out_dir
            << "/{imu.csv,mocap.csv,truth.csv,truth.json}\n";
}

void Register(CLI::App& app) {
  auto opts = std::make_shared<SimulateOptions>();
  CLI::App* cmd =
      app.add_subcommand("simulate",
                         "Simulate raw IMU + mocap logs with exact truth (tests A-E, calibration, "
                         "alignment)");
  cmd->add_option("--scenario", opts->scenario, "scenario name")
      ->required()
      ->check(CLI::IsMember(sim::ScenarioNames()));
  cmd->add_option("--seed", opts->seed, "random seed (same seed = same sensor and rig)")
      ->capture_default_str();
  cmd->add_option("--out-dir", opts->out_dir, "output directory (created if needed)")->required();
  cmd->add_option("--params", opts->params,
                  "parameters JSON overriding the defaults (sections rate_hz, motion, "
                  "gyroscope, accelerometer, magnetometer, field, mocap, scenario; the "
                  "effective values are written to truth.json 'params')")
      ->check(CLI::ExistingFile);
  cmd->add_option("--duration", opts->duration_s,
                  "duration in s (default: the scenario's; truncates or holds the final state)");
  cmd->callback([opts]() { Run(*opts); });
}

const CommandRegistrar kRegistrar("simulate", &Register);

}  // namespace
}  // namespace mimu::apps
