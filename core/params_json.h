// Strict params JSON: the one way mimukit reads a JSON object into a Params struct (and writes
// the effective parameters back). Used by the filters' and the simulator's params; the
// smoother's table-driven reader can use it too (see ParamsReader).
//
// Reading is strict so that a typo in a sweep config or a --params file never passes silently:
// keys absent keep the struct's values (its defaults or a preset), a present key must have the
// field's type, and ParamsReader::Finish() rejects every key no field consumed. Each error is a
// mimu::Error naming the key path and what was expected, in one format:
//   "<where>: key '<key>' must be <what>"   e.g. "params.gyroscope: key 'bias_std_dps' must be
//                                                 a number"
//   "<where>: unknown key '<key>'"           e.g. "filter 'gda' params.bias_lowpass: unknown key
//                                                 'cutof_hz'"
// where <where> is the path of the object (the caller's label, then ".<key>" per nesting level).
//
// Two ways to use it, freely mixed:
//   * A field list. A struct with
//       template <class V> void Visit(V& v) { v("key", &field); v.Section("sub", &sub); ... }
//     is read by ReadParams(j, where, &p) and written by WriteParams(p), so reading, writing and
//     the unknown-key check share one list and cannot drift apart.
//   * Direct calls, for readers with presets or range checks:
//       ParamsReader r(j, where);
//       r.AtLeast("beta", 0.0, &p.beta);
//       SubFromJson(r.Object("sub"), r.Path("sub"), &p.sub);
//       r.Finish();
#ifndef MIMU_CORE_PARAMS_JSON_H_
#define MIMU_CORE_PARAMS_JSON_H_

#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "core/conventions.h"
#include "core/io/json_io.h"

namespace mimu::io {

/// The names of an enumerated field and their values, e.g.
/// {{"off", MagMode::kOff}, {"full", MagMode::kFull}}. JSON holds the name.
template <class T>
using Choices = std::vector<std::pair<const char*, T>>;

/// Reads the keys of one JSON object into fields and remembers which keys were read, so that
/// Finish() can reject the rest. Every read of a key that is absent leaves the field unchanged.
class ParamsReader {
 public:
  /// `where` names the object in messages: a caller's label ("params", "filter 'gda' params",
  /// a file name) or a key path. `j` must be an object or null (null reads as {}); it must
  /// outlive the reader.
  ParamsReader(const Json& j, std::string where);

  /// A finite number (an integer is fine).
  void operator()(const char* key, double* out);
  /// An integer.
  void operator()(const char* key, int* out);
  /// true or false.
  void operator()(const char* key, bool* out);
  void operator()(const char* key, std::string* out);
  /// An array of 3 finite numbers.
  void operator()(const char* key, Vec3* out);
  /// An array of 3 rows of 3 finite numbers.
  void operator()(const char* key, Mat3* out);
  /// Optional fields: null (or a value) sets them, null meaning "not given".
  void operator()(const char* key, std::optional<double>* out);
  void operator()(const char* key, std::optional<Vec3>* out);
  void operator()(const char* key, std::optional<Mat3>* out);
  /// A quaternion as [w, x, y, z] (file order), normalised on read; zero norm is an error.
  void operator()(const char* key, std::optional<Quat>* out);

  /// A finite number that must be >= lo.
  void AtLeast(const char* key, double lo, double* out);

  /// A string that names one of `choices`; *out becomes that choice's value.
  template <class T>
  void OneOf(const char* key, const Choices<T>& choices, T* out) {
    const Json* v = Find(key);
    if (v == nullptr) return;
    if (v->is_string()) {
      for (const auto& [name, value] : choices) {
        if (v->get_ref<const std::string&>() == name) {
          *out = value;
          return;
        }
      }
    }
    std::vector<const char*> names;
    for (const auto& choice : choices) names.push_back(choice.first);
    ThrowNotOneOf(key, names, *v);
  }

  /// A nested struct with a Visit() field list, read strictly; absent or null keeps it as it is.
  template <class P>
  void Section(const char* key, P* p) {
    const Json* v = Find(key);
    if (v == nullptr) return;
    ParamsReader sub(*v, Path(key));
    p->Visit(sub);
    sub.Finish();
  }

  /// The sub-object at `key` for a reader that takes JSON (read it with where = Path(key)); a
  /// null JSON value when absent or null (as Section()). Marks the key as read; present but
  /// neither null nor an object is an error.
  const Json& Object(const char* key);

  /// Throws on the first key of the object that no read consumed.
  void Finish() const;

  /// The key path of a key of this object: "<where>.<key>".
  std::string Path(const char* key) const { return where_ + "." + key; }
  const std::string& where() const { return where_; }

  /// A finite number with lo <= *out < hi (e.g. a Gauss–Markov coefficient in [0, 1)).
  void InHalfOpenRange(const char* key, double lo, double hi, double* out);

 private:
  /// The value at `key` (marking it as read), or nullptr when absent.
  const Json* Find(const char* key);
  /// "<where>: key '<key>' must be <what>".
  [[noreturn]] void ThrowMustBe(const char* key, const std::string& what) const;
  [[noreturn]] void ThrowNotOneOf(const char* key, const std::vector<const char*>& names,
                                  const Json& got) const;
  double Number(const Json& v, const char* key) const;
  Vec3 Vector3(const Json& v, const char* key) const;
  Mat3 Matrix3(const Json& v, const char* key) const;
  Quat Quaternion(const Json& v, const char* key) const;

  const Json& j_;
  std::string where_;
  std::set<std::string> read_;
};

/// Writes fields into a JSON object: the counterpart of ParamsReader for Visit() field lists
/// and for the effective parameters of a run (e.g. truth.json "params"). Optional fields that
/// are not set are written as null; Vec3/Mat3/Quat as in core/io/json_io.h.
class ParamsWriter {
 public:
  void operator()(const char* key, const double* v) { j_[key] = *v; }
  void operator()(const char* key, const int* v) { j_[key] = *v; }
  void operator()(const char* key, const bool* v) { j_[key] = *v; }
  void operator()(const char* key, const std::string* v) { j_[key] = *v; }
  void operator()(const char* key, const Vec3* v) { j_[key] = ToJson(*v); }
  void operator()(const char* key, const Mat3* v) { j_[key] = ToJson(*v); }
  void operator()(const char* key, const std::optional<double>* v);
  void operator()(const char* key, const std::optional<Vec3>* v);
  void operator()(const char* key, const std::optional<Mat3>* v);
  void operator()(const char* key, const std::optional<Quat>* v);
  /// Range checks are the reader's business; the writer writes the number.
  void AtLeast(const char* key, double /*lo*/, const double* v) { (*this)(key, v); }
  /// Writes the name of *v's choice (a value missing from `choices` is a programmer error).
  template <class T>
  void OneOf(const char* key, const Choices<T>& choices, const T* v) {
    for (const auto& [name, value] : choices) {
      if (value == *v) {
        j_[key] = name;
        return;
      }
    }
    NoChoiceFor(key);
  }
  template <class P>
  void Section(const char* key, P* p) {
    ParamsWriter sub;
    p->Visit(sub);
    j_[key] = sub.json();
  }
  const Json& json() const { return j_; }

  /// Range checks are the reader's business; the writer writes the number.
  void InHalfOpenRange(const char* key, double /*lo*/, double /*hi*/, const double* v) {
    (*this)(key, v);
  }

 private:
  [[noreturn]] static void NoChoiceFor(const char* key);

  Json j_ = Json::object();
};

/// Applies `j` onto `p` strictly (see ParamsReader); `where` names `j` in messages.
template <class P>
void ReadParams(const Json& j, const std::string& where, P* p) {
  ParamsReader r(j, where);
  p->Visit(r);
  r.Finish();
}

/// The JSON of `p`'s Visit() field list (every field, the effective parameters).
template <class P>
Json WriteParams(const P& p) {
  ParamsWriter w;
  const_cast<P&>(p).Visit(w);  // Visit only reads the fields through a writer
  return w.json();
}

}  // namespace mimu::io

#endif  // MIMU_CORE_PARAMS_JSON_H_
