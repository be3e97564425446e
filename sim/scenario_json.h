// The JSON and name edge of the simulator: --params objects onto SimParams, the truth.json
// document of a run, and RunScenario by scenario name with a params object (as apps/simulate
// and tests use it). The typed path is sim/scenarios.h.
#ifndef MIMU_SIM_SCENARIO_JSON_H_
#define MIMU_SIM_SCENARIO_JSON_H_

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "sim/scenarios.h"

namespace mimu::sim {

/// Applies a --params JSON object onto `p` (strict: unknown keys, wrong types and bad ranges
/// throw mimu::Error naming the key path).
void ApplyParamsJson(const nlohmann::json& j, SimParams* p);
nlohmann::json SimParamsToJson(const SimParams& p);

/// What truth.json holds: the true calibration and alignment in the format of
/// core/io/json_io.h (so CalibrationFromJson and AlignmentFromJson read it), the sensor
/// errors, the mocap rig, the disturbance events and dipoles, and the effective params.
nlohmann::json TruthJson(const SimOutput& out);

/// DefaultSimParams(ParseScenario(name)). Throws mimu::Error for an unknown name.
SimParams DefaultSimParams(const std::string& name);
/// name in ScenarioNames(); `params` is applied onto DefaultSimParams(name); duration_s <= 0 →
/// scenario default. Throws mimu::Error on an unknown name or bad params.
SimOutput RunScenario(const std::string& name, uint64_t seed, const nlohmann::json& params = {},
                      double duration_s = -1);

}  // namespace mimu::sim

#endif  // MIMU_SIM_SCENARIO_JSON_H_
