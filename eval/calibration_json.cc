#include "eval/calibration_json.h"

#include <sstream>

#include "core/conventions.h"
#include "core/params_json.h"

namespace mimu::eval {

io::Json CalibrationResultToJson(const calib::CalibrationResult& r,
                                 const calib::CalibrateParams& params, const std::string& input) {
  const io::Json all = io::ToJson(r.calibration);
  io::Json j;
  // Version 2 only with segments (core/io/json_io.h), so other files stay readable as before.
  j["version"] = r.calibration.mag_hard_iron_segments.empty()
                     ? kCalibrationJsonVersion
                     : io::kCalibrationFormatVersionWithSegments;
  io::Json diag;
  diag["input"] = input;
  if (r.gyro) {
    const calib::GyroBiasEstimate& g = *r.gyro;
    j["gyroscope"] = {{"bias_rad_s", io::ToJson(g.bias)}};
    const bool scaled = r.gyro_scale && r.gyro_scale->ok;
    if (scaled) j["gyroscope"]["scale"] = io::ToJson(r.gyro_scale->scale);
    io::Json intervals = io::Json::array();
    for (const auto& iv : g.intervals) {
      intervals.push_back({{"t_begin_s", iv.t_begin},
                           {"t_end_s", iv.t_end},
                           {"samples", iv.samples},
                           {"bias_rad_s", io::ToJson(iv.bias)},
                           {"std_error_rad_s", io::ToJson(iv.std_error)}});
    }
    diag["gyroscope"] = {
        {"bias_std_error_rad_s", io::ToJson(g.std_error)},
        {"static_samples", g.static_samples},
        {"max_interval_deviation_rad_s", g.max_deviation_rad_s},
        {"drift_rad_s_per_s", io::ToJson(g.drift_rad_s2)},
        {"scale_estimated", scaled},
        {"scale_why_not", r.gyro_scale ? r.gyro_scale->why_not : ""},
        {"scale_rotations", r.gyro_scale ? r.gyro_scale->rotations : 0},
        {"scale_up_rms_before_deg", r.gyro_scale ? r.gyro_scale->rms_before_deg : 0.0},
        {"scale_up_rms_after_deg", r.gyro_scale ? r.gyro_scale->rms_after_deg : 0.0},
        {"intervals", intervals}};
  }
  if (r.acc) {
    if (r.acc->ok) j["accelerometer"] = all["accelerometer"];
    diag["accelerometer"] = {{"estimated", r.acc->ok},
                             {"why_not", r.acc->why_not},
                             {"poses", r.acc->poses},
                             {"coverage", r.acc->coverage},
                             {"norm_rms_before_m_s2", r.acc->rms_before},
                             {"norm_rms_after_m_s2", r.acc->rms_after}};
  }
  if (r.mag) {
    const calib::MagFit& m = *r.mag;
    j["magnetometer"] = all["magnetometer"];
    // An unknown dip (no still samples) is left out rather than written as 0, which readers
    // of the calibration JSON would take as a dip of 0° (the magnetic equator).
    if (!m.dip_known) j["magnetometer"].erase("dip_deg");
    diag["magnetometer"] = {{"fit_type", calib::MagFitTypeName(m.type)},
                            {"samples", m.samples},
                            {"samples_used", m.samples_used},
                            {"dip_samples", m.dip_samples},
                            {"norm_spread_before", m.norm_spread_before},
                            {"norm_spread_after", m.norm_spread_after},
                            {"dip_spread_before_deg", m.dip_spread_before_deg},
                            {"dip_spread_after_deg", m.dip_spread_after_deg},
                            {"residual_rms", m.residual_rms},
                            {"downweighted_fraction", m.downweighted_fraction},
                            {"coverage", m.coverage},
                            {"gravity_coverage", m.gravity_coverage},
                            {"second_rotation_axis", m.second_axis},
                            {"soft_iron_condition", m.condition},
                            {"rotation_estimated", m.type == calib::MagFitType::kFull},
                            {"dip_known", m.dip_known},
                            {"hard_iron_std", io::ToJson(m.hard_iron_std)},
                            {"soft_iron_std", io::ToJson(m.soft_iron_std)},
                            {"field_magnitude_std", m.field_magnitude_std},
                            {"rotation_std_deg", io::ToJson(m.rotation_std_deg)},
                            {"dip_std_deg", m.dip_std_deg},
                            {"warnings", m.warnings},
                            {"ceres_brief_report", m.ceres_brief_report}};
  }
  if (r.segments) {
    const calib::HardIronSegmentation& h = *r.segments;
    io::Json segs = io::Json::array();
    for (const calib::HardIronSegmentFit& f : h.segments) {
      segs.push_back({{"t_start_s", f.t_start_s},
                      {"t_end_s", f.t_end_s},
                      {"hard_iron", io::ToJson(f.hard_iron)},
                      {"hard_iron_std", io::ToJson(f.hard_iron_std)},
                      {"method", f.method},
                      {"norm_fit_refusal", f.norm_fit_refusal},
                      {"coverage", f.coverage},
                      {"norm_spread_before", f.norm_spread_before},
                      {"norm_spread_after", f.norm_spread_after}});
    }
    io::Json transients = io::Json::array();
    for (const auto& t : h.transients) {
      transients.push_back({{"t_start_s", t.first}, {"t_end_s", t.second}});
    }
    diag["hard_iron_segments"] = {{"used", h.used},
                                  {"why", h.why},
                                  {"windows", h.windows},
                                  {"noise_scale", h.noise_scale},
                                  {"chi2_threshold", h.threshold},
                                  {"change_times_s", h.change_times_s},
                                  {"segments", segs},
                                  {"transients", transients},
                                  {"shared_segment", h.shared_segment},
                                  {"shared_source", h.shared_source},
                                  {"norm_spread_single", h.norm_spread_single},
                                  {"norm_spread_segmented", h.norm_spread_segmented}};
  }
  diag["params"] = io::WriteParams(params);
  j["diagnostics"] = diag;
  return j;
}

std::string CalibrationSummary(const calib::CalibrationResult& r) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  if (r.gyro) {
    const auto& g = *r.gyro;
    os.precision(4);
    os << "gyroscope bias [deg/s]: " << (g.bias * kRadToDeg).transpose() << " (± "
       << (g.std_error * kRadToDeg).maxCoeff() << ", " << g.intervals.size()
       << " static intervals, largest deviation " << g.max_deviation_rad_s * kRadToDeg << "); ";
    if (r.gyro_scale && r.gyro_scale->ok) {
      os << "scale from " << r.gyro_scale->rotations << " rotations (up mismatch "
         << r.gyro_scale->rms_before_deg << " -> " << r.gyro_scale->rms_after_deg << " deg)\n";
    } else {
      os << "scale not estimated ("
         << (r.gyro_scale ? r.gyro_scale->why_not : std::string("--gyro-scale not given")) << ")\n";
    }
  }
  if (r.acc) {
    os.precision(3);
    if (r.acc->ok) {
      os << "accelerometer: bias [m/s^2] " << r.acc->bias.transpose() << " from " << r.acc->poses
         << " static poses (|a| - g rms " << r.acc->rms_before << " -> " << r.acc->rms_after
         << " m/s^2)\n";
    } else {
      os << "accelerometer: not estimated (" << r.acc->why_not << ")\n";
    }
  }
  if (r.mag) {
    const auto& m = *r.mag;
    os.precision(2);
    os << "magnetometer (" << calib::MagFitTypeName(m.type) << "): norm spread "
       << 100 * m.norm_spread_before << " % -> " << 100 * m.norm_spread_after << " %, dip spread "
       << m.dip_spread_before_deg << " -> " << m.dip_spread_after_deg << " deg, coverage "
       << m.coverage << ", down-weighted " << 100 * m.downweighted_fraction << " %\n  field "
       << m.field_magnitude << ", dip ";
    if (m.dip_known) {
      os << m.dip_deg << " deg";
    } else {
      os << "unknown (no still samples)";
    }
    os << (m.type == calib::MagFitType::kFull ? ", rotation to IMU " : ", rotation not estimated");
    if (m.type == calib::MagFitType::kFull)
      os << AngleBetween(m.q_imu_mag, Quat::Identity()) * kRadToDeg << " deg";
    os << "\n";
    for (const auto& w : m.warnings) os << "  warning: " << w << "\n";
  }
  if (r.segments) {
    const calib::HardIronSegmentation& h = *r.segments;
    os.precision(2);
    if (!h.used) {
      os << "hard-iron segments: none (" << h.why << ")\n";
    } else {
      os << "hard-iron segments: " << h.segments.size() << " (" << h.why << "; soft iron from "
         << h.shared_source << ", top-level hard iron segment " << h.shared_segment << "'s)\n";
      for (size_t k = 0; k < h.segments.size(); ++k) {
        const calib::HardIronSegmentFit& f = h.segments[k];
        os << "  " << k << ": t " << f.t_start_s << " - " << f.t_end_s << " s, hard iron "
           << f.hard_iron.transpose() << " (" << f.method << "), norm spread "
           << 100 * f.norm_spread_before << " % -> " << 100 * f.norm_spread_after << " %\n";
      }
      for (const auto& t : h.transients) {
        os << "  transient: t " << t.first << " - " << t.second << " s (top-level hard iron)\n";
      }
    }
  }
  return os.str();
}

}  // namespace mimu::eval
