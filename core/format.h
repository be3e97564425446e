// Number formatting for messages and summaries.
#ifndef MIMU_CORE_FORMAT_H_
#define MIMU_CORE_FORMAT_H_

#include <ios>
#include <sstream>
#include <string>

namespace mimu {

/// `v` in fixed notation with `digits` digits after the point (e.g. 0.031 for coverage).
inline std::string FormatFixed(double v, int digits) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(digits);
  os << v;
  return os.str();
}

}  // namespace mimu

#endif  // MIMU_CORE_FORMAT_H_
