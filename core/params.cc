#include "core/params.h"

#include <cmath>
#include <sstream>

#include "core/error.h"

namespace mimu::io {
namespace {

std::string Text(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

}  // namespace

bool Range::Contains(double x) const {
  if (!std::isfinite(x)) return false;
  if (lo_open ? !(x > lo) : !(x >= lo)) return false;
  return hi_open ? x < hi : x <= hi;
}

std::string Range::Describe(bool integer) const {
  const char* kind = integer ? "an integer" : "a number";
  if (std::isinf(hi)) {
    if (lo == 0.0 && lo_open) return integer ? "a positive integer" : "a positive number";
    if (std::isinf(lo)) return std::string(integer ? "an integer" : "a finite number");
    return std::string(kind) + (lo_open ? " > " : " >= ") + Text(lo);
  }
  return std::string("in ") + (lo_open ? "(" : "[") + Text(lo) + ", " + Text(hi) +
         (hi_open ? ")" : "]");
}

void ParamsChecker::operator()(const char* key, const double* v, const Range& range) {
  if (!range.Contains(*v)) {
    throw Error(where_ + ": key '" + key + "' must be " + range.Describe() + ", got " + Text(*v));
  }
}

void ParamsChecker::operator()(const char* key, const int* v, const Range& range) {
  if (!range.Contains(*v)) {
    throw Error(where_ + ": key '" + key + "' must be " + range.Describe(true) + ", got " +
                std::to_string(*v));
  }
}

void ParamsChecker::operator()(const char* key, const std::optional<double>* v,
                               const Range& range) {
  if (v->has_value()) (*this)(key, &**v, range);
}

}  // namespace mimu::io
