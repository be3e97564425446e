// The JSON edge of IMU <-> mocap alignment (calib/alignment.h): alignment.json as `mimu align`
// writes it, and its short human summary. The four alignment keys sit at the top level, where
// core/io/json_io.h AlignmentFromJson reads them, beside "version", the gyro bias, the
// standard errors and the diagnostics.
#ifndef MIMU_EVAL_ALIGNMENT_JSON_H_
#define MIMU_EVAL_ALIGNMENT_JSON_H_

#include <string>

#include "calib/alignment.h"
#include "core/io/json_io.h"

namespace mimu::eval {

/// Format version of alignment.json (the "version" key).
inline constexpr int kAlignmentJsonVersion = 1;

/// alignment.json: {"version", "q_imu_marker_wxyz", "q_earth_mocap_wxyz", "time_offset_s",
/// "clock_drift_ppm", "gyro_bias_rad_s", "standard_errors", "diagnostics"} with the effective
/// params and the input names under diagnostics.
io::Json AlignmentResultToJson(const calib::AlignmentResult& r,
                               const calib::AlignmentParams& params, const std::string& imu_input,
                               const std::string& mocap_input);

/// A few lines for a terminal: the estimates with their standard errors, residuals, warnings.
std::string AlignmentSummary(const calib::AlignmentResult& r);

}  // namespace mimu::eval

#endif  // MIMU_EVAL_ALIGNMENT_JSON_H_
