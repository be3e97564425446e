#include "filters/orientation_filter.h"

#include <cmath>

#include "filters/quat_math.h"

namespace mimu::filters {

Quat QuatFromAccMag(const Vec3& acc, const Vec3* mag) {
  const double acc_norm = acc.norm();
  if (!(acc_norm > 0.0)) return Quat::Identity();
  const Vec3 up = acc / acc_norm;
  if (mag != nullptr) {
    // TRIAD, gravity dominant (Eq. 1–3): up exact, east ⊥ up from m × up (the field's horizontal
    // part points north, so m × up points east), north = up × east. R_ES has rows east, north, up.
    const Vec3 east_raw = mag->cross(up);
    const double n = east_raw.norm();
    if (n > 1e-9 * mag->norm() && n > 0.0) {
      return QuatFromMatrix(internal::TriadRotation(east_raw / n, up));
    }
  }
  // Inclination only, yaw 0: up = R^T e_z = [−sin θ, cos θ sin φ, cos θ cos φ] (Eq. 7).
  const double roll = std::atan2(up.y(), up.z());
  const double pitch = std::atan2(-up.x(), std::hypot(up.y(), up.z()));
  return QuatFromEulerZyx(roll, pitch, 0.0);
}

}  // namespace mimu::filters
