#include "core/params_json.h"

#include <glog/logging.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>

#include "core/error.h"

namespace mimu::io {
namespace {

/// Quaternions with a norm below this are rejected (no direction to normalise to).
constexpr double kMinQuatNorm = 1e-9;

/// An integer JSON value that an int holds (get<int>() would wrap larger ones silently).
bool FitsInt(const Json& v) {
  if (v.is_number_unsigned()) {
    return v.get<uint64_t>() <= static_cast<uint64_t>(std::numeric_limits<int>::max());
  }
  const int64_t i = v.get<int64_t>();
  return i >= std::numeric_limits<int>::min() && i <= std::numeric_limits<int>::max();
}

}  // namespace

ParamsReader::ParamsReader(const Json& j, std::string where) : j_(j), where_(std::move(where)) {
  if (!j_.is_null() && !j_.is_object()) throw Error(where_ + ": must be a JSON object");
}

void ParamsReader::operator()(const char* key, double* out) {
  if (const Json* v = Find(key)) *out = Number(*v, key);
}

void ParamsReader::operator()(const char* key, int* out) {
  const Json* v = Find(key);
  if (v == nullptr) return;
  if (!v->is_number_integer() || !FitsInt(*v)) ThrowMustBe(key, "an integer");
  *out = v->get<int>();
}

void ParamsReader::operator()(const char* key, bool* out) {
  const Json* v = Find(key);
  if (v == nullptr) return;
  if (!v->is_boolean()) ThrowMustBe(key, "true or false");
  *out = v->get<bool>();
}

void ParamsReader::operator()(const char* key, std::string* out) {
  const Json* v = Find(key);
  if (v == nullptr) return;
  if (!v->is_string()) ThrowMustBe(key, "a string");
  *out = v->get<std::string>();
}

void ParamsReader::operator()(const char* key, Vec3* out) {
  if (const Json* v = Find(key)) *out = Vector3(*v, key);
}

void ParamsReader::operator()(const char* key, Mat3* out) {
  if (const Json* v = Find(key)) *out = Matrix3(*v, key);
}

void ParamsReader::operator()(const char* key, std::optional<double>* out) {
  if (const Json* v = Find(key)) {
    *out = v->is_null() ? std::nullopt : std::optional<double>(Number(*v, key));
  }
}

void ParamsReader::operator()(const char* key, std::optional<Vec3>* out) {
  if (const Json* v = Find(key)) {
    *out = v->is_null() ? std::nullopt : std::optional<Vec3>(Vector3(*v, key));
  }
}

void ParamsReader::operator()(const char* key, std::optional<Mat3>* out) {
  if (const Json* v = Find(key)) {
    *out = v->is_null() ? std::nullopt : std::optional<Mat3>(Matrix3(*v, key));
  }
}

void ParamsReader::operator()(const char* key, std::optional<Quat>* out) {
  if (const Json* v = Find(key)) {
    *out = v->is_null() ? std::nullopt : std::optional<Quat>(Quaternion(*v, key));
  }
}

void ParamsReader::operator()(const char* key, double* out, const Range& range) {
  const Json* v = Find(key);
  if (v == nullptr) return;
  const double d = Number(*v, key);
  if (!range.Contains(d)) ThrowMustBe(key, range.Describe() + ", got " + v->dump());
  *out = d;
}

void ParamsReader::operator()(const char* key, int* out, const Range& range) {
  const Json* v = Find(key);
  if (v == nullptr) return;
  if (!v->is_number_integer() || !FitsInt(*v)) ThrowMustBe(key, range.Describe(true));
  const int i = v->get<int>();
  if (!range.Contains(i)) ThrowMustBe(key, range.Describe(true) + ", got " + v->dump());
  *out = i;
}

void ParamsReader::operator()(const char* key, std::optional<double>* out, const Range& range) {
  const Json* v = Find(key);
  if (v == nullptr) return;
  if (v->is_null()) {
    *out = std::nullopt;
    return;
  }
  const double d = Number(*v, key);
  if (!range.Contains(d)) ThrowMustBe(key, range.Describe() + " or null, got " + v->dump());
  *out = d;
}

const Json& ParamsReader::Object(const char* key) {
  static const Json kNull;
  const Json* v = Find(key);
  // Absent and null read alike, as in Section(): "not given".
  if (v == nullptr || v->is_null()) return kNull;
  if (!v->is_object()) ThrowMustBe(key, "a JSON object");
  return *v;
}

void ParamsReader::Finish() const {
  if (!j_.is_object()) return;
  for (auto it = j_.begin(); it != j_.end(); ++it) {
    if (read_.count(it.key()) == 0) throw Error(where_ + ": unknown key '" + it.key() + "'");
  }
}

const Json* ParamsReader::Find(const char* key) {
  read_.insert(key);
  if (!j_.is_object()) return nullptr;
  const auto it = j_.find(key);
  return it == j_.end() ? nullptr : &*it;
}

void ParamsReader::ThrowMustBe(const char* key, const std::string& what) const {
  throw Error(where_ + ": key '" + key + "' must be " + what);
}

void ParamsReader::ThrowNotOneOf(const char* key, const std::vector<const char*>& names,
                                 const Json& got) const {
  std::string list;
  for (const char* name : names) list += (list.empty() ? "\"" : ", \"") + std::string(name) + "\"";
  ThrowMustBe(key, "one of " + list + ", got " + got.dump());
}

double ParamsReader::Number(const Json& v, const char* key) const {
  if (!v.is_number()) ThrowMustBe(key, "a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) ThrowMustBe(key, "finite");
  return d;
}

Vec3 ParamsReader::Vector3(const Json& v, const char* key) const {
  if (!v.is_array() || v.size() != 3) ThrowMustBe(key, "an array of 3 numbers");
  return Vec3(Number(v[0], key), Number(v[1], key), Number(v[2], key));
}

Mat3 ParamsReader::Matrix3(const Json& v, const char* key) const {
  const char* kWhat = "3 rows of 3 numbers";
  if (!v.is_array() || v.size() != 3) ThrowMustBe(key, kWhat);
  Mat3 m;
  for (int r = 0; r < 3; ++r) {
    const Json& row = v[static_cast<size_t>(r)];
    if (!row.is_array() || row.size() != 3) ThrowMustBe(key, kWhat);
    for (int c = 0; c < 3; ++c) m(r, c) = Number(row[static_cast<size_t>(c)], key);
  }
  return m;
}

Quat ParamsReader::Quaternion(const Json& v, const char* key) const {
  if (!v.is_array() || v.size() != 4) ThrowMustBe(key, "[w, x, y, z]");
  const Quat q = QuatFromWxyz(Number(v[0], key), Number(v[1], key), Number(v[2], key),
                              Number(v[3], key));  // file order [w, x, y, z]
  if (q.norm() < kMinQuatNorm) ThrowMustBe(key, "a quaternion of non-zero norm");
  return q.normalized();
}

void ParamsWriter::operator()(const char* key, const std::optional<double>* v) {
  j_[key] = v->has_value() ? Json(**v) : Json();
}

void ParamsWriter::operator()(const char* key, const std::optional<Vec3>* v) {
  j_[key] = v->has_value() ? ToJson(**v) : Json();
}

void ParamsWriter::operator()(const char* key, const std::optional<Mat3>* v) {
  j_[key] = v->has_value() ? ToJson(**v) : Json();
}

void ParamsWriter::operator()(const char* key, const std::optional<Quat>* v) {
  j_[key] = v->has_value() ? QuatToJson(**v) : Json();
}

void ParamsWriter::NoChoiceFor(const char* key) {
  LOG(FATAL) << "params key '" << key << "': value has no name in its Choices list";
  std::abort();  // not reached; LOG(FATAL) does not return
}

}  // namespace mimu::io
