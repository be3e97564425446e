// JSON (de)serialisation of Calibration and Alignment (nlohmann-json), and JSON file helpers.
// Quaternions are arrays [w, x, y, z]; matrices are arrays of rows.
//
// Calibration JSON:
//   {"gyroscope": {"bias_rad_s": [3], "scale": [[3]x3]},
//    "accelerometer": {"bias": [3], "scale": [[3]x3]},
//    "magnetometer": {"hard_iron": [3], "soft_iron": [[3]x3], "rotation_to_imu_wxyz": [4],
//                     "field_magnitude": x, "dip_deg": x,
//                     "hard_iron_segments": [{"t_start_s": x, "t_end_s": x, "hard_iron": [3]}]}}
//   Missing sections/keys keep the identity/zero defaults. hard_iron_segments is optional
//   (format version 2; a file without it is version 1 and reads as before).
// Alignment JSON: the four keys at the top level (alignment.json of mimu align, which adds its
// diagnostics beside them) or nested as {"alignment": {...}} (truth.json, ToJson):
//   {"q_imu_marker_wxyz": [4], "q_earth_mocap_wxyz": [4], "time_offset_s": x,
//    "clock_drift_ppm": x}       with t_mocap = (1 + clock_drift_ppm·1e-6) t_imu + time_offset_s
#ifndef MIMU_CORE_IO_JSON_IO_H_
#define MIMU_CORE_IO_JSON_IO_H_

#include <nlohmann/json.hpp>
#include <string>

#include "core/types.h"

namespace mimu::io {

using Json = nlohmann::json;

/// The calibration JSON's format version: 1 without hard-iron segments, 2 with them. Writers
/// put 2 only when a file has segments, so a file without them stays readable by older readers.
inline constexpr int kCalibrationFormatVersionWithSegments = 2;

Json ToJson(const Calibration& c);
/// Throws mimu::Error naming `source` and the key on a wrong type or size, when none of the
/// sections gyroscope / accelerometer / magnetometer is given, or when a given section holds
/// none of its known keys. Other keys are allowed beside the sections and within them.
Calibration CalibrationFromJson(const Json& j, const std::string& source);
Json ToJson(const Alignment& a);
Alignment AlignmentFromJson(const Json& j, const std::string& source);

/// Reads and parses a JSON file (mimu::Error with the parser's position on failure).
Json ReadJsonFile(const std::string& path);
/// Writes pretty JSON atomically.
void WriteJsonFile(const std::string& path, const Json& j);

/// Helpers for params structs and sections: read an optional key into `out` (type-checked).
void JsonGet(const Json& j, const char* key, double* out, const std::string& source);
void JsonGet(const Json& j, const char* key, int* out, const std::string& source);
void JsonGet(const Json& j, const char* key, bool* out, const std::string& source);
void JsonGet(const Json& j, const char* key, Vec3* out, const std::string& source);
void JsonGet(const Json& j, const char* key, Mat3* out, const std::string& source);
/// Quaternion stored as [w, x, y, z]; normalised on read.
void JsonGetQuat(const Json& j, const char* key, Quat* out, const std::string& source);
Json ToJson(const Vec3& v);
Json ToJson(const Mat3& m);
Json QuatToJson(const Quat& q);

}  // namespace mimu::io

#endif  // MIMU_CORE_IO_JSON_IO_H_
