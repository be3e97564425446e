// Strict params JSON: the one way mimukit reads a JSON object into a Params struct (and writes
// the effective parameters back). Every params struct of the toolkit is read through it from its
// Visit() field list (core/params.h).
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
//       r.OneOf("preset", PresetChoices(), &preset);  // before the fields it selects
//       r("init_average_s", &x, io::AtLeast(0.0));
//       p.Visit(r);
//       r.Finish();
#ifndef MIMU_CORE_PARAMS_JSON_H_
#define MIMU_CORE_PARAMS_JSON_H_

#include <optional>
#include <set>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/conventions.h"
#include "core/io/json_io.h"
#include "core/params.h"

namespace mimu::io {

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

  /// Numbers that must lie in `range` (an optional one only when set).
  void operator()(const char* key, double* out, const Range& range);
  void operator()(const char* key, int* out, const Range& range);
  void operator()(const char* key, std::optional<double>* out, const Range& range);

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
  template <class T>
  void operator()(const char* key, const T* v, const Range& /*range*/) {
    (*this)(key, v);
  }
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

/// A params struct from its defaults with `j` applied strictly (see ReadParams).
template <class P>
P ParamsFromJson(const Json& j, const std::string& where) {
  P p;
  ReadParams(j, where, &p);
  return p;
}

/// The JSON of `p`'s Visit() field list (every field, the effective parameters).
template <class P>
Json WriteParams(const P& p) {
  ParamsWriter w;
  const_cast<P&>(p).Visit(w);  // Visit only reads the fields through a writer
  return w.json();
}

/// One documented key of a Visit() list: its dotted path, its value in `p` (the defaults when
/// `p` is default-constructed) as JSON text, and what it may be (range, choices or type).
struct ParamDoc {
  std::string path;
  std::string value;
  std::string allowed;
};

/// Documentation rows of a Visit() list, in its order (sections flattened into dotted paths).
class ParamsDocumenter {
 public:
  explicit ParamsDocumenter(std::string prefix = "") : prefix_(std::move(prefix)) {}
  template <class T>
  void operator()(const char* key, const T* v) {
    Add(key, v, TypeName(v));
  }
  template <class T>
  void operator()(const char* key, const T* v, const Range& range) {
    const bool integer = std::is_same_v<T, int>;
    Add(key, v,
        range.Describe(integer) + (std::is_same_v<T, std::optional<double>> ? ", or null" : ""));
  }
  template <class T>
  void OneOf(const char* key, const Choices<T>& choices, const T* v) {
    std::string names;
    for (const auto& c : choices) names += (names.empty() ? "" : " | ") + std::string(c.first);
    ParamsWriter w;
    w.OneOf(key, choices, v);
    rows_.push_back({prefix_ + key, w.json()[key].dump(), names});
  }
  template <class P>
  void Section(const char* key, P* p) {
    ParamsDocumenter sub(prefix_ + key + ".");
    p->Visit(sub);
    rows_.insert(rows_.end(), sub.rows_.begin(), sub.rows_.end());
  }
  const std::vector<ParamDoc>& rows() const { return rows_; }

 private:
  template <class T>
  void Add(const char* key, const T* v, const std::string& allowed) {
    ParamsWriter w;
    w(key, v);
    rows_.push_back({prefix_ + key, w.json()[key].dump(), allowed});
  }
  static std::string TypeName(const double*) { return "a number"; }
  static std::string TypeName(const int*) { return "an integer"; }
  static std::string TypeName(const bool*) { return "true or false"; }
  static std::string TypeName(const std::string*) { return "a string"; }
  static std::string TypeName(const Vec3*) { return "[x, y, z]"; }
  static std::string TypeName(const Mat3*) { return "3 rows of 3 numbers"; }
  static std::string TypeName(const std::optional<double>*) { return "a number or null"; }
  static std::string TypeName(const std::optional<Vec3>*) { return "[x, y, z] or null"; }
  static std::string TypeName(const std::optional<Mat3>*) { return "3x3 rows or null"; }
  static std::string TypeName(const std::optional<Quat>*) { return "[w, x, y, z] or null"; }

  std::string prefix_;
  std::vector<ParamDoc> rows_;
};

/// The documentation rows of `p`'s Visit() list (see ParamsDocumenter).
template <class P>
std::vector<ParamDoc> DescribeParams(const P& p) {
  ParamsDocumenter d;
  const_cast<P&>(p).Visit(d);  // the documenter only reads the fields
  return d.rows();
}

}  // namespace mimu::io

#endif  // MIMU_CORE_PARAMS_JSON_H_
