// JSON (de)serialisation of SmootherParams. One table lists every field once, so reading,
// writing and the unknown-key check cannot drift apart.
#include <cmath>
#include <string>
#include <variant>
#include <vector>

#include "core/error.h"
#include "core/params_json.h"
#include "smoother/smoother.h"

namespace mimu::smoother {
namespace {

using Field = std::variant<double*, int*, bool*, std::string*>;

std::vector<std::pair<const char*, Field>> Fields(SmootherParams& p) {
  return {
      {"knot_rate_hz", &p.knot_rate_hz},
      {"bias_segment_s", &p.bias_segment_s},
      {"gyr_noise_density", &p.gyr_noise_density},
      {"gyr_rate_error", &p.gyr_rate_error},
      {"gyr_bias_random_walk", &p.gyr_bias_random_walk},
      {"gyr_bias_prior_sigma", &p.gyr_bias_prior_sigma},
      {"gyr_scale_prior_sigma", &p.gyr_scale_prior_sigma},
      {"acc_noise_density", &p.acc_noise_density},
      {"acc_at_sample_time", &p.acc_at_sample_time},
      {"velocity_sigma", &p.velocity_sigma},
      {"velocity_corr_time_s", &p.velocity_corr_time_s},
      {"velocity_huber", &p.velocity_huber},
      {"estimate_mag_delay", &p.estimate_mag_delay},
      {"mag_delay_s", &p.mag_delay_s},
      {"mag_delay_max_s", &p.mag_delay_max_s},
      {"mag_noise_rel", &p.mag_noise_rel},
      {"mag_cauchy", &p.mag_cauchy},
      {"estimate_hard_iron", &p.estimate_hard_iron},
      {"mag_hard_iron_prior_rel", &p.mag_hard_iron_prior_rel},
      {"estimate_soft_iron", &p.estimate_soft_iron},
      {"mag_soft_iron_prior_sigma", &p.mag_soft_iron_prior_sigma},
      {"mag_soft_iron_min_coverage", &p.mag_soft_iron_min_coverage},
      {"mag_auto_hard_iron_rel", &p.mag_auto_hard_iron_rel},
      {"mag_hard_iron_min_coverage", &p.mag_hard_iron_min_coverage},
      {"mag_segment_hard_iron", &p.mag_segment_hard_iron},
      {"mag_segment_min_s", &p.mag_segment_min_s},
      {"mag_segment_fit_rel", &p.mag_segment_fit_rel},
      {"mag_norm_threshold_rel", &p.mag_norm_threshold_rel},
      {"mag_dip_threshold_deg", &p.mag_dip_threshold_deg},
      {"mag_heading_threshold_deg", &p.mag_heading_threshold_deg},
      {"mag_heading_check_max_rate", &p.mag_heading_check_max_rate},
      {"mag_hysteresis", &p.mag_hysteresis},
      {"mag_soft_weight", &p.mag_soft_weight},
      {"mag_min_clean_s", &p.mag_min_clean_s},
      {"mag_margin_s", &p.mag_margin_s},
      {"ref_window_s", &p.ref_window_s},
      {"ref_field_magnitude", &p.ref_field_magnitude},
      {"ref_dip_deg", &p.ref_dip_deg},
      {"acc_bias_prior_sigma", &p.acc_bias_prior_sigma},
      {"acc_disturbance_threshold", &p.acc_disturbance_threshold},
      {"use_rest", &p.use_rest},
      {"rest_gyr_threshold", &p.rest_gyr_threshold},
      {"rest_acc_var_max", &p.rest_acc_var_max},
      {"rest_min_duration_s", &p.rest_min_duration_s},
      {"rest_margin_s", &p.rest_margin_s},
      {"rest_sigma", &p.rest_sigma},
      {"max_iterations", &p.max_iterations},
      {"detection_iterations", &p.detection_iterations},
      {"num_threads", &p.num_threads},
      {"outer_iterations", &p.outer_iterations},
      {"init_filter", &p.init_filter},
      {"compute_covariance", &p.compute_covariance},
      {"verbose", &p.verbose},
  };
}

const io::Choices<MagMode>& MagModes() {
  static const io::Choices<MagMode> kModes = {
      {"off", MagMode::kOff}, {"full", MagMode::kFull}, {"heading", MagMode::kHeadingOnly}};
  return kModes;
}

}  // namespace

/// Range checks, one per key, so the error names the key and the allowed range.
void SmootherParams::Validate(const std::string& source) const {
  const SmootherParams& p = *this;
  auto fail = [&](const char* key, const char* what) {
    throw Error(source + ": smoother params: key '" + key + "' must be " + what);
  };
  const std::pair<const char*, double> positive[] = {
      {"knot_rate_hz", p.knot_rate_hz},
      {"bias_segment_s", p.bias_segment_s},
      {"gyr_noise_density", p.gyr_noise_density},
      {"gyr_bias_random_walk", p.gyr_bias_random_walk},
      {"gyr_bias_prior_sigma", p.gyr_bias_prior_sigma},
      {"acc_noise_density", p.acc_noise_density},
      {"velocity_sigma", p.velocity_sigma},
      {"velocity_corr_time_s", p.velocity_corr_time_s},
      {"velocity_huber", p.velocity_huber},
      {"mag_noise_rel", p.mag_noise_rel},
      {"mag_delay_max_s", p.mag_delay_max_s},
      {"mag_cauchy", p.mag_cauchy},
      {"mag_hard_iron_prior_rel", p.mag_hard_iron_prior_rel},
      {"mag_soft_iron_prior_sigma", p.mag_soft_iron_prior_sigma},
      {"mag_segment_fit_rel", p.mag_segment_fit_rel},
      {"mag_norm_threshold_rel", p.mag_norm_threshold_rel},
      {"mag_dip_threshold_deg", p.mag_dip_threshold_deg},
      {"mag_heading_threshold_deg", p.mag_heading_threshold_deg},
      {"mag_heading_check_max_rate", p.mag_heading_check_max_rate},
      {"acc_disturbance_threshold", p.acc_disturbance_threshold},
      {"rest_gyr_threshold", p.rest_gyr_threshold},
      {"rest_acc_var_max", p.rest_acc_var_max},
      {"rest_sigma", p.rest_sigma},
  };
  for (const auto& [key, value] : positive) {
    if (!(value > 0.0) || !std::isfinite(value)) fail(key, "a positive number");
  }
  const std::pair<const char*, double> non_negative[] = {
      {"gyr_rate_error", p.gyr_rate_error},
      {"gyr_scale_prior_sigma", p.gyr_scale_prior_sigma},
      {"mag_hard_iron_min_coverage", p.mag_hard_iron_min_coverage},
      {"mag_auto_hard_iron_rel", p.mag_auto_hard_iron_rel},
      {"mag_soft_iron_min_coverage", p.mag_soft_iron_min_coverage},
      {"mag_segment_min_s", p.mag_segment_min_s},
      {"mag_soft_weight", p.mag_soft_weight},
      {"mag_min_clean_s", p.mag_min_clean_s},
      {"mag_margin_s", p.mag_margin_s},
      {"ref_window_s", p.ref_window_s},
      {"ref_field_magnitude", p.ref_field_magnitude},
      {"acc_bias_prior_sigma", p.acc_bias_prior_sigma},
      {"rest_min_duration_s", p.rest_min_duration_s},
      {"rest_margin_s", p.rest_margin_s},
  };
  for (const auto& [key, value] : non_negative) {
    if (!(value >= 0.0) || !std::isfinite(value)) fail(key, "a number >= 0");
  }
  if (!(p.mag_hysteresis > 0.0 && p.mag_hysteresis <= 1.0)) {
    fail("mag_hysteresis", "in (0, 1]");
  }
  if (!(std::abs(p.ref_dip_deg) < 90.0)) fail("ref_dip_deg", "in (-90, 90)");
  if (!(std::abs(p.mag_delay_s) <= 1.0)) fail("mag_delay_s", "a number of seconds in [-1, 1]");
  const std::pair<const char*, int> at_least_one[] = {
      {"max_iterations", p.max_iterations},
      {"detection_iterations", p.detection_iterations},
      {"outer_iterations", p.outer_iterations},
      {"num_threads", p.num_threads},
  };
  for (const auto& [key, value] : at_least_one) {
    if (value < 1) fail(key, "an integer >= 1");
  }
}

SmootherParams SmootherParams::FromJson(const nlohmann::json& j, const std::string& source) {
  SmootherParams p;
  io::ParamsReader r(j, source + ": smoother params");
  for (auto& [key, field] : Fields(p)) {
    std::visit([&r, key = key](auto* ptr) { r(key, ptr); }, field);
  }
  r.OneOf("mag_mode", MagModes(), &p.mag_mode);
  r.Finish();
  p.Validate(source);
  return p;
}

nlohmann::json SmootherParams::ToJson() const {
  SmootherParams copy = *this;
  io::ParamsWriter w;
  for (auto& [key, field] : Fields(copy)) {
    std::visit([&w, key = key](auto* ptr) { w(key, ptr); }, field);
  }
  w.OneOf("mag_mode", MagModes(), &copy.mag_mode);
  return w.json();
}

namespace {

/// A 3×3 matrix as three JSON rows.
nlohmann::json Rows(const Mat3& m) {
  return {{m(0, 0), m(0, 1), m(0, 2)}, {m(1, 0), m(1, 1), m(1, 2)}, {m(2, 0), m(2, 1), m(2, 2)}};
}

}  // namespace

nlohmann::json SmootherSummary::ToJson() const {
  nlohmann::json j;
  j["usable"] = usable;
  j["initial_cost"] = initial_cost;
  j["final_cost"] = final_cost;
  j["iterations"] = iterations;
  j["solve_time_s"] = solve_time_s;
  j["total_time_s"] = total_time_s;
  j["num_knots"] = num_knots;
  j["knot_interval_samples"] = knot_interval;
  j["field_magnitude"] = field_magnitude;
  j["dip_deg"] = dip_deg;
  j["hard_iron"] = {hard_iron.x(), hard_iron.y(), hard_iron.z()};
  j["hard_iron_estimated"] = hard_iron_estimated;
  j["hard_iron_start"] = {hard_iron_start.x(), hard_iron_start.y(), hard_iron_start.z()};
  j["hard_iron_auto"] = hard_iron_auto;
  j["soft_iron"] = Rows(soft_iron);
  j["soft_iron_estimated"] = soft_iron_estimated;
  j["mag_direction_coverage"] = mag_direction_coverage;
  j["acc_bias"] = {acc_bias.x(), acc_bias.y(), acc_bias.z()};
  j["gyr_scale"] = Rows(gyr_scale);
  j["mag_rejected_fraction"] = mag_rejected_fraction;
  j["acc_disturbed_fraction"] = acc_disturbed_fraction;
  j["rest_fraction"] = rest_fraction;
  j["mag_delay_s"] = mag_delay_s;
  j["mag_delay_estimated"] = mag_delay_estimated;
  j["ceres_brief_report"] = brief_report;
  return j;
}

}  // namespace mimu::smoother
