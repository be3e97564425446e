// JSON (de)serialisation of Calibration and Alignment (key reference: core/io/json_io.h and
// data/README.md). Every error names the source (file or caller-given label) and the key.
#include "core/io/json_io.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <initializer_list>
#include <string>

#include "core/error.h"
#include "core/io/csv.h"

namespace mimu::io {
namespace {

/// Indentation of written JSON files (spaces).
constexpr int kJsonIndent = 2;

[[noreturn]] void KeyError(const std::string& source, const char* key, const std::string& what) {
  throw Error(source + ": key '" + key + "': " + what);
}

double NumberAt(const Json& v, const std::string& source, const char* key) {
  if (!v.is_number()) KeyError(source, key, "expected a number, got " + v.dump());
  return v.get<double>();
}

/// The object j[key], or nullptr when absent; an error when present but not an object.
const Json* Section(const Json& j, const char* key, const std::string& source) {
  if (!j.is_object()) throw Error(source + ": expected a JSON object");
  const auto it = j.find(key);
  if (it == j.end()) return nullptr;
  if (!it->is_object()) KeyError(source, key, "expected an object, got " + it->dump());
  return &*it;
}

void GetVector(const Json& j, const char* key, double* out, int n, const std::string& source) {
  const auto it = j.find(key);
  if (it == j.end()) return;
  if (!it->is_array() || static_cast<int>(it->size()) != n) {
    KeyError(source, key,
             "expected an array of " + std::to_string(n) + " numbers, got " + it->dump());
  }
  for (int i = 0; i < n; ++i) out[i] = NumberAt((*it)[static_cast<size_t>(i)], source, key);
}

}  // namespace

void JsonGet(const Json& j, const char* key, double* out, const std::string& source) {
  const auto it = j.find(key);
  if (it == j.end()) return;
  *out = NumberAt(*it, source, key);
}

void JsonGet(const Json& j, const char* key, int* out, const std::string& source) {
  const auto it = j.find(key);
  if (it == j.end()) return;
  if (!it->is_number_integer()) KeyError(source, key, "expected an integer, got " + it->dump());
  *out = it->get<int>();
}

void JsonGet(const Json& j, const char* key, bool* out, const std::string& source) {
  const auto it = j.find(key);
  if (it == j.end()) return;
  if (!it->is_boolean()) KeyError(source, key, "expected true or false, got " + it->dump());
  *out = it->get<bool>();
}

void JsonGet(const Json& j, const char* key, Vec3* out, const std::string& source) {
  double v[3] = {(*out)[0], (*out)[1], (*out)[2]};
  GetVector(j, key, v, 3, source);
  *out = Vec3(v[0], v[1], v[2]);
}

void JsonGet(const Json& j, const char* key, Mat3* out, const std::string& source) {
  const auto it = j.find(key);
  if (it == j.end()) return;
  const std::string what = "expected a 3 x 3 matrix as an array of 3 rows of 3 numbers, got ";
  if (!it->is_array() || it->size() != 3) KeyError(source, key, what + it->dump());
  Mat3 m;
  for (int r = 0; r < 3; ++r) {
    const Json& row = (*it)[static_cast<size_t>(r)];
    if (!row.is_array() || row.size() != 3) KeyError(source, key, what + it->dump());
    for (int c = 0; c < 3; ++c) m(r, c) = NumberAt(row[static_cast<size_t>(c)], source, key);
  }
  *out = m;
}

void JsonGetQuat(const Json& j, const char* key, Quat* out, const std::string& source) {
  if (j.find(key) == j.end()) return;
  double v[4];
  GetVector(j, key, v, 4, source);  // file order [w, x, y, z]
  const Quat q = QuatFromWxyz(v[0], v[1], v[2], v[3]);
  const double norm = q.norm();
  if (!(norm > 1e-9) || !std::isfinite(norm)) {
    KeyError(source, key, "quaternion [w, x, y, z] has zero or non-finite norm");
  }
  *out = q.normalized();
}

Json ToJson(const Vec3& v) { return Json::array({v[0], v[1], v[2]}); }

Json ToJson(const Mat3& m) {
  Json rows = Json::array();
  for (int r = 0; r < 3; ++r) rows.push_back(Json::array({m(r, 0), m(r, 1), m(r, 2)}));
  return rows;
}

Json QuatToJson(const Quat& q) {
  const Vec4 wxyz = QuatToWxyz(q);  // file order [w, x, y, z]
  return Json::array({wxyz[0], wxyz[1], wxyz[2], wxyz[3]});
}

Json ToJson(const Calibration& c) {
  Json j;
  j["gyroscope"] = {{"bias_rad_s", ToJson(c.gyr_bias)}, {"scale", ToJson(c.gyr_scale)}};
  j["accelerometer"] = {{"bias", ToJson(c.acc_bias)}, {"scale", ToJson(c.acc_scale)}};
  j["magnetometer"] = {{"hard_iron", ToJson(c.mag_hard_iron)},
                       {"soft_iron", ToJson(c.mag_soft_iron)},
                       {"rotation_to_imu_wxyz", QuatToJson(c.q_imu_mag)},
                       {"field_magnitude", c.field_magnitude},
                       {"dip_deg", c.dip_deg}};
  if (!c.mag_hard_iron_segments.empty()) {
    Json segs = Json::array();
    for (const MagHardIronSegment& s : c.mag_hard_iron_segments) {
      segs.push_back(
          {{"t_start_s", s.t_start_s}, {"t_end_s", s.t_end_s}, {"hard_iron", ToJson(s.hard_iron)}});
    }
    j["magnetometer"]["hard_iron_segments"] = segs;
  }
  return j;
}

namespace {

/// Reads the optional "version" of a calibration or alignment file: a format newer than this
/// reader knows (kKnownVersion: calibration 2, alignment 1) is an error rather than a silent
/// misreading.
void CheckFormatVersion(const Json& j, const std::string& source, int kKnownVersion) {
  if (!j.is_object() || !j.contains("version")) return;
  const Json& v = j["version"];
  if (!v.is_number_integer() || v.get<long long>() < 1) {
    KeyError(source, "version", "must be a positive integer, got " + v.dump());
  }
  if (v.get<long long>() > kKnownVersion) {
    KeyError(source, "version",
             "format version " + v.dump() + " is newer than this mimukit reads (" +
                 std::to_string(kKnownVersion) + ")");
  }
}

/// A correction matrix read from a calibration must be usable as one: all entries finite (JSON
/// number overflow such as 1e999 parses to inf) and invertible, since a singular matrix maps
/// every reading onto a plane or a line and the calibration could not be undone.
void CheckInvertible(const Mat3& m, const std::string& source, const char* key) {
  if (!m.allFinite()) KeyError(source, key, "matrix has a non-finite entry: " + ToJson(m).dump());
  const Eigen::JacobiSVD<Mat3> svd(m);
  const Vec3& s = svd.singularValues();  // descending
  if (!(s[0] > 0.0) || !(s[2] > 1e-9 * s[0])) {
    KeyError(source, key, "matrix is singular (not invertible): " + ToJson(m).dump());
  }
}

/// magnetometer.hard_iron_segments: an array of {"t_start_s", "t_end_s", "hard_iron"}, all
/// three required, finite, sorted by time and not overlapping (core/types.h MagHardIronSegment).
void ReadHardIronSegments(const Json& m, const std::string& source, Calibration* c) {
  const auto it = m.find("hard_iron_segments");
  if (it == m.end()) return;
  constexpr const char* kKey = "hard_iron_segments";
  if (!it->is_array()) KeyError(source, kKey, "expected an array of segments, got " + it->dump());
  for (size_t i = 0; i < it->size(); ++i) {
    const Json& e = (*it)[i];
    const std::string key = std::string(kKey) + "[" + std::to_string(i) + "]";
    if (!e.is_object()) KeyError(source, key.c_str(), "expected an object, got " + e.dump());
    for (const char* k : {"t_start_s", "t_end_s", "hard_iron"}) {
      if (!e.contains(k)) KeyError(source, key.c_str(), std::string("missing '") + k + "'");
    }
    const std::string src = source + ": " + key;
    MagHardIronSegment seg;
    JsonGet(e, "t_start_s", &seg.t_start_s, src);
    JsonGet(e, "t_end_s", &seg.t_end_s, src);
    JsonGet(e, "hard_iron", &seg.hard_iron, src);
    c->mag_hard_iron_segments.push_back(seg);
  }
  c->ValidateHardIronSegments(source + ": key '" + kKey + "'");
}

}  // namespace

Calibration CalibrationFromJson(const Json& j, const std::string& source) {
  CheckFormatVersion(j, source, kCalibrationFormatVersionWithSegments);
  Calibration c;
  // Other keys may sit beside the sections (truth.json of the simulator carries noise figures
  // and the alignment), but a calibration that would change nothing is a mistake: no section
  // at all, or a section none of whose keys is known (a misspelt key would be ignored).
  auto require_known = [&](const Json* sec, const char* name,
                           std::initializer_list<const char*> keys) {
    if (sec == nullptr) return;
    for (const char* k : keys)
      if (sec->contains(k)) return;
    std::string list;
    for (const char* k : keys) list += std::string(list.empty() ? "" : ", ") + "'" + k + "'";
    throw Error(source + ": key '" + name + "': none of its known keys (" + list + ") is given");
  };
  const Json* g = Section(j, "gyroscope", source);
  const Json* a = Section(j, "accelerometer", source);
  const Json* m = Section(j, "magnetometer", source);
  if (!g && !a && !m) {
    throw Error(source +
                ": not a calibration: none of the sections 'gyroscope', 'accelerometer', "
                "'magnetometer' is given");
  }
  require_known(g, "gyroscope", {"bias_rad_s", "scale"});
  require_known(a, "accelerometer", {"bias", "scale"});
  require_known(m, "magnetometer",
                {"hard_iron", "soft_iron", "rotation_to_imu_wxyz", "field_magnitude", "dip_deg",
                 "hard_iron_segments"});
  if (g) {
    const std::string s = source + ": gyroscope";
    JsonGet(*g, "bias_rad_s", &c.gyr_bias, s);
    JsonGet(*g, "scale", &c.gyr_scale, s);
    CheckInvertible(c.gyr_scale, s, "scale");
  }
  if (a) {
    const std::string s = source + ": accelerometer";
    JsonGet(*a, "bias", &c.acc_bias, s);
    JsonGet(*a, "scale", &c.acc_scale, s);
    CheckInvertible(c.acc_scale, s, "scale");
  }
  if (m) {
    const std::string s = source + ": magnetometer";
    JsonGet(*m, "hard_iron", &c.mag_hard_iron, s);
    JsonGet(*m, "soft_iron", &c.mag_soft_iron, s);
    CheckInvertible(c.mag_soft_iron, s, "soft_iron");
    JsonGetQuat(*m, "rotation_to_imu_wxyz", &c.q_imu_mag, s);
    JsonGet(*m, "field_magnitude", &c.field_magnitude, s);
    JsonGet(*m, "dip_deg", &c.dip_deg, s);
    ReadHardIronSegments(*m, s, &c);
  }
  return c;
}

Json ToJson(const Alignment& a) {
  Json j;
  j["alignment"] = {{"q_imu_marker_wxyz", QuatToJson(a.q_imu_marker)},
                    {"q_earth_mocap_wxyz", QuatToJson(a.q_earth_mocap)},
                    {"time_offset_s", a.time_offset_s},
                    {"clock_drift_ppm", a.clock_drift_ppm}};
  return j;
}

Alignment AlignmentFromJson(const Json& j, const std::string& source) {
  CheckFormatVersion(j, source, /*kKnownVersion=*/1);
  Alignment a;
  // Nested under "alignment" (truth.json, older files) or at the top level (mimu align).
  const Json* s = Section(j, "alignment", source);
  std::string src = source + ": alignment";
  if (s == nullptr) {
    if (!j.is_object() || !j.contains("q_imu_marker_wxyz")) {
      throw Error(source + ": neither an 'alignment' object nor a top-level 'q_imu_marker_wxyz'");
    }
    s = &j;
    src = source;
  }
  JsonGetQuat(*s, "q_imu_marker_wxyz", &a.q_imu_marker, src);
  JsonGetQuat(*s, "q_earth_mocap_wxyz", &a.q_earth_mocap, src);
  JsonGet(*s, "time_offset_s", &a.time_offset_s, src);
  JsonGet(*s, "clock_drift_ppm", &a.clock_drift_ppm, src);
  return a;
}

Json ReadJsonFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(path + ": file does not exist");
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) throw Error(path + ": cannot open: " + std::strerror(errno));
  std::string content;
  char buf[1 << 14];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof(buf), f)) > 0) content.append(buf, n);
  std::fclose(f);
  if (content.find_first_not_of(" \t\r\n") == std::string::npos) {
    throw Error(path + ": file is empty");
  }
  try {
    return Json::parse(content);
  } catch (const Json::parse_error& e) {
    // e.byte is the 1-based byte offset of the error; turn it into line:col for the message.
    size_t line = 1, col = 1;
    const size_t upto = std::min(content.size(), e.byte > 0 ? e.byte - 1 : 0);
    for (size_t i = 0; i < upto; ++i) {
      if (content[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    throw Error(path + ":" + std::to_string(line) + ":" + std::to_string(col) +
                ": invalid JSON: " + e.what());
  } catch (const Json::exception& e) {
    // Errors without a position, such as a number too large for a double (1e999).
    throw Error(path + ": invalid JSON: " + e.what());
  }
}

void WriteJsonFile(const std::string& path, const Json& j) {
  WriteFileAtomic(path, j.dump(kJsonIndent) + "\n");
}

}  // namespace mimu::io
