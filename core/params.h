// Parameters as field lists: the part of mimukit's one parameter mechanism that needs no JSON,
// so that estimator headers can declare their params without nlohmann.
//
// A params struct lists its fields once, in a member template
//   template <class V> void Visit(V& v) {
//     v("key", &field);                          // any field
//     v("rate_hz", &rate_hz, io::Positive());    // a number with its allowed range
//     v.OneOf("mode", ModeChoices(), &mode);     // an enum by name
//     v.Section("sub", &sub);                    // a nested params struct
//   }
// and visitors walk it: core/params_json.h reads JSON strictly (unknown keys and ranges are
// errors naming the key path), writes it, and documents every key (DescribeParams);
// CheckParams() below checks the ranges of values set in code. So a key, its default (the
// member initialiser) and its range each exist once.
#ifndef MIMU_CORE_PARAMS_H_
#define MIMU_CORE_PARAMS_H_

#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace mimu::io {

/// The allowed values of a number field, declared in its Visit() list:
///   v("knot_rate_hz", &knot_rate_hz, io::Positive());
/// The reader checks it when it reads the key, CheckParams() checks it on values set in code,
/// and DescribeParams() documents it, so a range is written once.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;  ///< lo itself is excluded
  bool hi_open = false;  ///< hi itself is excluded
  /// Finite and within the bounds.
  bool Contains(double x) const;
  /// What a value must be, as in error messages: "a positive number", "a number >= 0",
  /// "an integer >= 1", "in (0, 1]".
  std::string Describe(bool integer = false) const;
};
/// x > 0.
inline Range Positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
/// x >= lo.
inline Range AtLeast(double lo) { return {lo, std::numeric_limits<double>::infinity()}; }
/// lo <= x <= hi.
inline Range Closed(double lo, double hi) { return {lo, hi}; }
/// lo <= x < hi.
inline Range ClosedOpen(double lo, double hi) { return {lo, hi, false, true}; }
/// lo < x <= hi.
inline Range OpenClosed(double lo, double hi) { return {lo, hi, true, false}; }
/// lo < x < hi.
inline Range Open(double lo, double hi) { return {lo, hi, true, true}; }

/// The names of an enumerated field and their values, e.g.
/// {{"off", MagMode::kOff}, {"full", MagMode::kFull}}. JSON holds the name.
template <class T>
using Choices = std::vector<std::pair<const char*, T>>;

/// Checks the ranges a Visit() list declares against the values a struct holds (set in code
/// rather than read), throwing mimu::Error "<where>.<path>: key '<key>' must be <range>" on the
/// first value outside its range. Other fields are not looked at.
class ParamsChecker {
 public:
  explicit ParamsChecker(std::string where) : where_(std::move(where)) {}
  template <class T>
  void operator()(const char* /*key*/, const T* /*v*/) {}
  void operator()(const char* key, const double* v, const Range& range);
  void operator()(const char* key, const int* v, const Range& range);
  void operator()(const char* key, const std::optional<double>* v, const Range& range);
  template <class T>
  void OneOf(const char* /*key*/, const Choices<T>& /*choices*/, const T* /*v*/) {}
  template <class P>
  void Section(const char* key, P* p) {
    ParamsChecker sub(where_ + "." + key);
    p->Visit(sub);
  }

 private:
  std::string where_;
};

/// Throws mimu::Error when a field of `p` is outside the range its Visit() list declares.
template <class P>
void CheckParams(const P& p, const std::string& where) {
  ParamsChecker c(where);
  const_cast<P&>(p).Visit(c);  // the checker only reads the fields
}

}  // namespace mimu::io

#endif  // MIMU_CORE_PARAMS_H_
