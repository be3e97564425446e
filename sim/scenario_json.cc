#include "sim/scenario_json.h"

#include <glog/logging.h>

#include <cmath>
#include <utility>

#include "core/error.h"
#include "core/io/json_io.h"
#include "core/params_json.h"

namespace mimu::sim {
namespace {

using Json = nlohmann::json;

Json Num(double v) { return std::abs(v) < 1e299 ? Json(v) : Json(); }  // null for ±inf

Json EventsJson(const std::vector<DisturbanceEvent>& events) {
  Json a = Json::array();
  for (const auto& e : events) {
    a.push_back({{"label", e.label},
                 {"start_s", Num(e.start_s)},
                 {"full_s", Num(e.full_s)},
                 {"release_s", Num(e.release_s)},
                 {"end_s", Num(e.end_s)},
                 {"magnitude_ratio", e.magnitude_ratio},
                 {"dip_change_deg", e.dip_change_deg},
                 {"heading_change_deg", e.heading_change_deg}});
  }
  return a;
}

Json DipolesJson(const std::vector<DipoleSource>& dipoles) {
  Json a = Json::array();
  for (const auto& d : dipoles) {
    Json keys = Json::array();
    for (const auto& k : d.distance_keys) keys.push_back({k.first, k.second});
    a.push_back({{"label", d.label},
                 {"moment_am2", io::ToJson(d.moment_am2)},
                 {"anchor_enu_m", io::ToJson(d.anchor_enu_m)},
                 {"direction_enu", io::ToJson(d.direction_enu)},
                 {"distance_keys_s_m", keys},
                 {"present_from_s", Num(d.present_from_s)},
                 {"present_until_s", Num(d.present_until_s)}});
  }
  return a;
}

// The sensor sections: what the truth knows beyond the calibration (sensitivities, final bias,
// noise densities, the field and the soft/hard iron distortion).
void AddSensorTruth(const SimOutput& out, Json* j) {
  const SimParams& p = out.params;
  const SensorErrors& se = out.sensor_errors;
  const int n = out.truth.size();
  (*j)["gyroscope"].update(Json{
      {"sensitivity", io::ToJson(se.gyr_k)},
      {"bias_final_rad_s", io::ToJson(Vec3(out.truth.gyr_bias.row(n - 1).transpose()))},
      {"noise_density_rad_s_sqrt_hz", p.sensor.gyroscope.noise_density_dps_sqrt_hz * kDegToRad},
      {"bias_random_walk_rad_s_sqrt_s",
       p.sensor.gyroscope.bias_random_walk_dps_sqrt_s * kDegToRad}});
  (*j)["accelerometer"].update(
      Json{{"sensitivity", io::ToJson(se.acc_k)},
           {"noise_density_m_s2_sqrt_hz",
            p.sensor.accelerometer.noise_density_ug_sqrt_hz * 1e-6 * kGravity}});
  (*j)["magnetometer"].update(
      Json{{"declination_deg", p.field.declination_deg},
           {"field_enu_ut", io::ToJson(EarthFieldEnu(p.field))},
           {"distortion", io::ToJson(se.mag_distortion)},
           {"noise_density_ut_sqrt_hz", p.sensor.magnetometer.noise_density_ut_sqrt_hz}});
}

Json MocapTruth(const SimOutput& out) {
  const MocapParams& m = out.params.mocap;
  Json markers = Json::array();
  for (int i = 0; i < m.num_markers; ++i) {
    markers.push_back(io::ToJson(out.mocap_setup.markers_marker_m[i]));
  }
  return {{"rate_hz", m.rate_hz},
          {"num_frames", out.mocap.size()},
          {"num_markers", m.num_markers},
          {"markers_marker_m", markers},
          {"lever_arm_imu_m", io::ToJson(out.mocap_setup.lever_arm_imu_m)},
          {"origin_enu_m", io::ToJson(out.mocap_setup.origin_enu_m)},
          {"orientation_noise_deg", m.orientation_noise_deg},
          {"marker_noise_m", m.marker_noise_m}};
}

}  // namespace

void ApplyParamsJson(const Json& j, SimParams* p) {
  io::ReadParams(j, "params", p);
  CheckSimParams(*p);
}

Json SimParamsToJson(const SimParams& p) { return io::WriteParams(p); }

Json TruthJson(const SimOutput& out) {
  const int n = out.truth.size();
  CHECK_GE(n, 2) << "TruthJson needs a simulated run";
  const VecX* disturbed = out.truth.extra.Find("mag_disturbed");
  CHECK(disturbed != nullptr) << "truth without mag_disturbed";
  // The calibration and alignment sections in the format of core/io/json_io.h, so that
  // CalibrationFromJson and AlignmentFromJson read truth.json, plus what else the truth knows.
  Json j = io::ToJson(out.true_calibration);
  j.update(io::ToJson(out.true_alignment));
  j["scenario"] = ScenarioName(out.scenario);
  j["seed"] = out.seed;
  j["rate_hz"] = out.params.rate_hz;
  j["duration_s"] = out.truth.t[n - 1];
  j["num_samples"] = n;
  AddSensorTruth(out, &j);
  j["mocap"] = MocapTruth(out);
  j["environment"] = {{"disturbed_flag_fraction", out.params.scenario.disturbed_flag_fraction},
                      {"disturbed_samples", static_cast<int>(disturbed->sum())},
                      {"events", EventsJson(out.events)},
                      {"dipoles", DipolesJson(out.dipoles)}};
  j["params"] = SimParamsToJson(out.params);
  return j;
}

SimParams DefaultSimParams(const std::string& name) {
  return DefaultSimParams(ParseScenario(name));
}

SimOutput RunScenario(const std::string& name, uint64_t seed, const Json& params,
                      double duration_s) {
  const Scenario scenario = ParseScenario(name);
  SimParams p = DefaultSimParams(scenario);
  ApplyParamsJson(params, &p);
  return RunScenario(scenario, seed, p, duration_s);
}

}  // namespace mimu::sim
