// Magnetic environment: the local earth field plus magnetic dipoles (magnets, ferromagnetic
// objects) that may move. Modelling disturbances as physical dipoles makes magnitude and dip
// change together, as in the measured fields of Fan, Li, Liu 2018, Figures 9, 10, 12 and 13,
// and makes the field depend on position (region P2 of test E, Section 3.5).
#ifndef MIMU_SIM_MAGNETIC_H_
#define MIMU_SIM_MAGNETIC_H_

#include <string>
#include <utility>
#include <vector>

#include "core/conventions.h"
#include "core/params.h"

namespace mimu::sim {

/// The undisturbed local geomagnetic field.
struct EarthFieldParams {
  /// Total intensity F, µT. Default 50 µT (mid-latitude Europe/China, IGRF order of magnitude).
  double magnitude_ut = 50.0;
  /// Inclination (dip) below the horizontal, deg; positive = field points down (northern
  /// hemisphere). Default 60°.
  double dip_deg = 60.0;
  /// Declination, deg, positive east of true north (geophysical convention). Default 0, so
  /// magnetic north is the ENU y axis and magnetometer-based yaw needs no correction.
  double declination_deg = 0.0;

  template <class V>
  void Visit(V& v) {
    v("magnitude_ut", &magnitude_ut, io::Positive());
    v("dip_deg", &dip_deg);
    v("declination_deg", &declination_deg);
  }
};

/// h_E = F [sin D cos I, cos D cos I, −sin I] in ENU (µT): horizontal part towards magnetic
/// north (declination D east of y), vertical part down for positive dip I.
Vec3 EarthFieldEnu(const EarthFieldParams& p);
/// The field with the given magnitude (µT), dip and declination (deg), same formula.
Vec3 FieldFromAngles(double magnitude_ut, double dip_deg, double declination_deg);
/// Dip (deg, positive down) and heading of the horizontal component (deg east of north) of an
/// ENU field.
double DipDeg(const Vec3& h_enu);
double HeadingDeg(const Vec3& h_enu);

/// Field (µT) at offset r (m, from the dipole to the point) of a point dipole with moment m
/// (A·m²): B = μ0/(4π |r|³) (3 (m·r̂) r̂ − m), μ0/(4π) = 1e-7 T·m/A.
Vec3 DipoleField(const Vec3& moment_am2, const Vec3& r);
/// The moment whose field at offset r is `field_ut` (inverse of the 3 r̂r̂ᵀ − I map,
/// (3 r̂r̂ᵀ − I)^{-1} = 1.5 r̂r̂ᵀ − I). Lets a scenario specify a disturbance by what the sensor
/// sees while the source stays a physical dipole.
Vec3 DipoleMomentForField(const Vec3& field_ut, const Vec3& r);

/// A dipole whose position moves along a ray from `anchor_enu_m` in direction `direction_enu`
/// at a distance that follows keyframes (time s, distance m) with minimum-jerk transitions
/// (constant before the first and after the last key). Absent (no field) outside
/// [present_from_s, present_until_s], e.g. a magnet brought in from and taken out of the room.
struct DipoleSource {
  std::string label;
  Vec3 moment_am2 = Vec3::Zero();  ///< in ENU
  Vec3 anchor_enu_m = Vec3::Zero();
  Vec3 direction_enu = Vec3::UnitX();
  std::vector<std::pair<double, double>> distance_keys;  ///< (t_s, distance_m), t increasing
  double present_from_s = -1e300;
  double present_until_s = 1e300;

  Vec3 PositionAt(double t) const;
  /// Field (µT, ENU) at point p and time t.
  Vec3 FieldAt(const Vec3& p, double t) const;
};

class MagneticEnvironment {
 public:
  explicit MagneticEnvironment(const EarthFieldParams& earth) : earth_(EarthFieldEnu(earth)) {}
  void Add(const DipoleSource& d) { dipoles_.push_back(d); }
  const Vec3& earth_field_enu() const { return earth_; }
  const std::vector<DipoleSource>& dipoles() const { return dipoles_; }
  /// The disturbance (sum of dipole fields), µT ENU.
  Vec3 DisturbanceAt(const Vec3& p, double t) const;
  /// Total field, µT ENU.
  Vec3 FieldAt(const Vec3& p, double t) const { return earth_ + DisturbanceAt(p, t); }

 private:
  Vec3 earth_;
  std::vector<DipoleSource> dipoles_;
};

}  // namespace mimu::sim

#endif  // MIMU_SIM_MAGNETIC_H_
