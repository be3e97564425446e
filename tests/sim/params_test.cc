// SimParams (sim/scenarios.h): every key of every scenario's parameter tree round-trips through
// JSON and changes only its own member; unknown keys and out-of-range values are errors naming
// the key path.
#include <gtest/gtest.h>

#include <string>

#include "core/error.h"
#include "core/params_json.h"
#include "sim/scenario_id.h"
#include "sim/scenarios.h"
#include "tests/core/expect_error.h"
#include "tests/params_check.h"

namespace mimu::sim {
namespace {

/// The leaves that are null (optional calibration errors and alignment), arrays or bounded
/// integers by default, set by hand to valid non-default values.
io::Json AllChanged(const SimParams& defaults) {
  const io::Json rot = {{1.01, 0.02, 0.0}, {0.0, 0.99, 0.01}, {0.0, 0.0, 1.0}};
  return testing::AllLeavesChanged(defaults,
                                   {{"accelerometer.bias_m_s2", {0.1, -0.2, 0.05}},
                                    {"accelerometer.sensitivity", rot},
                                    {"gyroscope.bias_rad_s", {0.01, 0.02, -0.03}},
                                    {"gyroscope.sensitivity", rot},
                                    {"magnetometer.distortion", rot},
                                    {"magnetometer.hard_iron_ut", {5.0, -3.0, 2.0}},
                                    {"magnetometer.rotation_to_imu_wxyz", {0.6, 0.8, 0.0, 0.0}},
                                    {"mocap.clock_drift_ppm", 12.5},
                                    {"mocap.q_earth_mocap_wxyz", {0.8, 0.0, 0.6, 0.0}},
                                    {"mocap.q_imu_marker_wxyz", {0.6, 0.0, 0.0, 0.8}},
                                    {"mocap.time_offset_s", 0.0373},
                                    {"mocap.num_markers", 3},
                                    {"motion.rotation_harmonics", 5},
                                    {"scenario.E.p1_enu_m", {0.1, 0.2, 0.9}},
                                    {"scenario.E.p2_enu_m", {1.6, 0.1, 0.7}},
                                    {"scenario.position_enu_m", {0.3, -0.2, 0.75}}});
}

TEST(SimParamsTest, EveryKeyOfEveryScenarioRoundTripsAndChangesAlone) {
  for (const ScenarioInfo& info : ScenarioTable()) {
    SCOPED_TRACE(info.name);
    const SimParams defaults = DefaultSimParams(info.id);
    const io::Json changed = AllChanged(defaults);
    // Round trip onto the scenario's defaults (the presets differ per scenario).
    SimParams p = defaults;
    io::ReadParams(changed, "params", &p);
    EXPECT_EQ(io::WriteParams(p), changed);
  }
  testing::ExpectEveryKeyRoundTrips<SimParams>(AllChanged(SimParams()), "params");
}

TEST(SimParamsTest, UnknownKeyIsAnErrorNamingItsPathAtEveryLevel) {
  testing::ExpectUnknownKeysRejected<SimParams>("params");
  testing::ExpectNoDuplicateKeys(SimParams());
}

TEST(SimParamsTest, OutOfRangeIsAnErrorNamingTheKeyPath) {
  using mimu::testing::ExpectErrorContains;
  ExpectErrorContains(
      [] {
        io::ParamsFromJson<SimParams>({{"rate_hz", 0}}, "params");
      },
      {"params: key 'rate_hz' must be a positive number"});
  ExpectErrorContains(
      [] {
        io::ParamsFromJson<SimParams>({{"mocap", {{"num_markers", 9}}}}, "params");
      },
      {"params.mocap: key 'num_markers' must be in [0, 5]"});
  // Set in code: the same ranges, checked before a run.
  SimParams p = DefaultSimParams(Scenario::kA);
  p.motion.rotation_harmonics = 0;
  ExpectErrorContains([&] { CheckSimParams(p); },
                      {"params.motion: key 'rotation_harmonics' must be in [1, 8]"});
  p = DefaultSimParams(Scenario::kA);
  p.mocap.gap_max_s = p.mocap.gap_min_s - 0.1;
  ExpectErrorContains([&] { CheckSimParams(p); }, {"params.mocap: key 'gap_max_s'"});
}

}  // namespace
}  // namespace mimu::sim
