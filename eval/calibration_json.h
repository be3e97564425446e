// The JSON edge of calibration from a log (calib/calibrate.h): calib.json as `mimu calibrate`
// writes it, and its short human summary. The calibration keys are those of the calibration
// JSON (data/README.md, core/io/json_io.h), so `mimu filter/smooth --calibration` read it
// directly; only the sections estimated are written, plus "version" and "diagnostics".
#ifndef MIMU_EVAL_CALIBRATION_JSON_H_
#define MIMU_EVAL_CALIBRATION_JSON_H_

#include <string>

#include "calib/calibrate.h"
#include "core/io/json_io.h"

namespace mimu::eval {

/// Format version of calib.json (the "version" key).
inline constexpr int kCalibrationJsonVersion = 1;

/// calib.json: {"version", "gyroscope"?, "accelerometer"?, "magnetometer"?, "diagnostics"}
/// with the effective params under diagnostics.params.
io::Json CalibrationResultToJson(const calib::CalibrationResult& r,
                                 const calib::CalibrateParams& params, const std::string& input);

/// A few lines for a terminal: what was estimated, spreads before/after, coverage, warnings.
std::string CalibrationSummary(const calib::CalibrationResult& r);

}  // namespace mimu::eval

#endif  // MIMU_EVAL_CALIBRATION_JSON_H_
