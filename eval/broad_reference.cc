#include "eval/broad_reference.h"

#include <limits>

namespace mimu::eval {

const std::map<std::string, VqfFigures>& OfflineVqfFigures() {
  static const std::map<std::string, VqfFigures> table = {
      {"02_undisturbed_slow_rotation_B", {1.01, 0.97, 0.31}},
      {"05_undisturbed_slow_rotation_with_breaks_B", {0.63, 0.57, 0.27}},
      {"07_undisturbed_fast_rotation_B", {1.71, 1.42, 0.96}},
      {"09_undisturbed_fast_rotation_with_breaks_B", {1.52, 1.26, 0.84}},
      {"11_undisturbed_slow_translation_B", {0.61, 0.55, 0.26}},
      {"14_undisturbed_slow_translation_with_breaks_B", {0.36, 0.27, 0.24}},
      {"16_undisturbed_fast_translation_B", {0.58, 0.39, 0.43}},
      {"18_undisturbed_fast_translation_with_breaks_B", {0.68, 0.41, 0.54}},
      {"25_disturbed_tapping_B", {1.24, 1.22, 0.27}},
      {"27_disturbed_phone_vibration_B", {6.41, 6.40, 0.28}},
      {"29_disturbed_stationary_magnet_B", {1.81, 1.60, 0.85}},
      {"31_disturbed_stationary_magnet_D", {3.98, 3.87, 0.92}},
      {"33_disturbed_attached_magnet_2cm", {1.81, 1.77, 0.39}},
      {"35_disturbed_attached_magnet_4cm", {1.41, 1.34, 0.43}},
  };
  return table;
}

VqfFigures OfflineVqfMean() { return {1.70, 1.57, 0.50}; }

VqfFigures OfflineVqfMeanOver(const std::vector<std::string>& trials) {
  double sum[3] = {0, 0, 0};
  int count = 0;
  for (const std::string& name : trials) {
    auto it = OfflineVqfFigures().find(name);
    if (it == OfflineVqfFigures().end()) continue;
    sum[0] += it->second.total;
    sum[1] += it->second.heading;
    sum[2] += it->second.inclination;
    ++count;
  }
  if (count == static_cast<int>(OfflineVqfFigures().size()) &&
      static_cast<int>(trials.size()) == count) {
    return OfflineVqfMean();
  }
  if (count == 0) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan, nan};
  }
  return {sum[0] / count, sum[1] / count, sum[2] / count};
}

}  // namespace mimu::eval
