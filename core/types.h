// Core data types of mimukit. Per-sample data lives in N x 3 (or N x 4) Eigen matrices, one
// row per sample. Orientation matrices store quaternions as rows [w, x, y, z] (file order, see
// core/conventions.h); use the accessors to get an Eigen quaternion.
#ifndef MIMU_CORE_TYPES_H_
#define MIMU_CORE_TYPES_H_

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "core/conventions.h"

namespace mimu {

using MatX3 = Eigen::Matrix<double, Eigen::Dynamic, 3>;
using MatX4 = Eigen::Matrix<double, Eigen::Dynamic, 4>;
using VecX = Eigen::VectorXd;

/// An IMU log. t strictly increasing (s); gyr rad/s, acc m/s² (specific force), mag µT (or
/// normalised units) in the sensor frame. mag has 0 rows when the log has no magnetometer.
struct ImuLog {
  VecX t;
  MatX3 gyr;
  MatX3 acc;
  MatX3 mag;

  int size() const { return static_cast<int>(t.size()); }
  bool has_mag() const { return mag.rows() > 0; }
  /// Mean sample interval (s); CHECK-fails on fewer than 2 samples.
  double MeanDt() const;
  /// Throws mimu::Error (prefixed by `source`) if sizes disagree, values are not finite or
  /// timestamps are not strictly increasing.
  void Validate(const std::string& source) const;
};

/// Named per-sample columns carried alongside a trajectory or log (flags, masks, diagnostics),
/// in insertion order. Column vectors have one entry per sample.
struct NamedColumns {
  std::vector<std::pair<std::string, VecX>> columns;

  /// Adds or replaces a column.
  void Set(const std::string& name, const VecX& values);
  /// nullptr when absent.
  const VecX* Find(const std::string& name) const;
  bool Has(const std::string& name) const { return Find(name) != nullptr; }
};

/// An orientation trajectory: q_ES (sensor to ENU) at each t, rows [w, x, y, z]. Optional gyro
/// bias (rad/s, 0 rows when absent) and extra named per-sample columns (e.g. `movement`,
/// `mag_disturbed`, `acc_disturbed`).
struct Trajectory {
  VecX t;
  MatX4 q_wxyz;
  MatX3 gyr_bias;
  NamedColumns extra;

  int size() const { return static_cast<int>(t.size()); }
  bool has_bias() const { return gyr_bias.rows() > 0; }
  Quat q(int i) const { return Quat(q_wxyz(i, 0), q_wxyz(i, 1), q_wxyz(i, 2), q_wxyz(i, 3)); }
  void set_q(int i, const Quat& q) { q_wxyz.row(i) << q.w(), q.x(), q.y(), q.z(); }
  /// Allocates n samples (orientation identity, no bias, no extra columns).
  void Resize(int n);
  /// Throws mimu::Error if sizes disagree, quaternions are not unit (1e-6) where finite, or t
  /// is not strictly increasing. NaN quaternion rows mark gaps and are allowed.
  void Validate(const std::string& source) const;
};

/// The parts one after the other (e.g. the stretches of a log split at its gaps). They must
/// carry the same extra columns and all or none a gyro bias; throws mimu::Error otherwise.
Trajectory ConcatTrajectories(const std::vector<Trajectory>& parts);

/// A motion-capture log on the mocap clock. q_wxyz is the marker-cluster frame's orientation
/// in the mocap world frame (q_mocap_marker), rows of NaN for missing frames; 0 rows when only
/// markers are present. markers holds M markers' positions (m) as N x 3M columns
/// [m0x m0y m0z m1x ...], NaN where a marker is not seen; 0 columns when absent.
struct MocapLog {
  VecX t;
  MatX4 q_wxyz;
  Eigen::MatrixXd markers;

  int size() const { return static_cast<int>(t.size()); }
  bool has_orientation() const { return q_wxyz.rows() > 0; }
  int num_markers() const { return static_cast<int>(markers.cols() / 3); }
};

/// A stretch of a log with its own magnetometer hard iron: a magnet or a ferromagnetic part fixed
/// to the IMU for a while is a new hard iron for that while (calib/hard_iron_segments.h). Times
/// on the log's clock (s), both ends inclusive; hard_iron in the magnetometer's unit and frame.
struct MagHardIronSegment {
  double t_start_s = 0.0;
  double t_end_s = 0.0;
  Vec3 hard_iron = Vec3::Zero();
};

/// Sensor calibration: the correction from raw readings to calibrated sensor-frame values.
///   gyr_cal = gyr_scale · (gyr_raw − gyr_bias)
///   acc_cal = acc_scale · (acc_raw − acc_bias)
///   mag_cal = R_imu_mag · A · (mag_raw − b)      (A: soft iron, b: hard iron, in mag frame)
/// Identity/zero defaults leave a log unchanged. field_magnitude (mag units) and dip_deg
/// describe the local reference field the magnetometer saw (0 when unknown).
struct Calibration {
  Vec3 gyr_bias = Vec3::Zero();
  Mat3 gyr_scale = Mat3::Identity();
  Vec3 acc_bias = Vec3::Zero();
  Mat3 acc_scale = Mat3::Identity();
  Vec3 mag_hard_iron = Vec3::Zero();
  Mat3 mag_soft_iron = Mat3::Identity();
  Quat q_imu_mag = Quat::Identity();
  double field_magnitude = 0.0;
  double dip_deg = 0.0;
  /// Optional hard iron per time segment, sorted and non-overlapping: a sample whose time lies
  /// in a segment uses that segment's hard_iron, every other sample mag_hard_iron. Empty (the
  /// default): one hard iron for the whole log.
  std::vector<MagHardIronSegment> mag_hard_iron_segments;

  /// The hard iron at time t (s): the segment containing t, else mag_hard_iron.
  Vec3 MagHardIronAt(double t) const;
  /// Throws mimu::Error (prefixed by `source`) when a segment has a non-finite value or
  /// t_end_s < t_start_s, or the segments are unsorted or overlap.
  void ValidateHardIronSegments(const std::string& source) const;
  /// Returns the calibrated copy of a raw log.
  ImuLog Apply(const ImuLog& raw) const;
  /// The inverse mapping: raw readings from calibrated ones (used by the simulator and tests).
  ImuLog Invert(const ImuLog& calibrated) const;
};

/// Alignment of a mocap system to the IMU.
///   q_earth_imu = q_earth_mocap ⊗ q_mocap_marker ⊗ q_imu_marker*
///   t_mocap = (1 + clock_drift_ppm·1e-6) · t_imu + time_offset_s
/// (time_offset_s is the mocap clock's reading when the IMU clock reads 0, so a mocap that
/// starts recording 2 s after the IMU on its own zero has time_offset_s ≈ −2).
struct Alignment {
  Quat q_imu_marker = Quat::Identity();
  Quat q_earth_mocap = Quat::Identity();
  double time_offset_s = 0.0;
  double clock_drift_ppm = 0.0;

  double ImuToMocapTime(double t_imu) const {
    return (1.0 + clock_drift_ppm * 1e-6) * t_imu + time_offset_s;
  }
  double MocapToImuTime(double t_mocap) const {
    return (t_mocap - time_offset_s) / (1.0 + clock_drift_ppm * 1e-6);
  }
  Quat EarthImu(const Quat& q_mocap_marker) const {
    return (q_earth_mocap * q_mocap_marker * q_imu_marker.conjugate()).normalized();
  }
};

}  // namespace mimu

#endif  // MIMU_CORE_TYPES_H_
