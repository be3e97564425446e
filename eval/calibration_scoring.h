// Scoring a calibration against the simulator's truth (issue 13's figures): the errors of each
// estimated quantity, and the magnetically disturbed variant of a calibration log.
#ifndef MIMU_EVAL_CALIBRATION_SCORING_H_
#define MIMU_EVAL_CALIBRATION_SCORING_H_

#include <cstdint>
#include <string>

#include "core/types.h"
#include "sim/scenarios.h"

namespace mimu::eval {

/// Errors of an estimated calibration against the simulator's truth. The soft iron's scale is
/// not observable (calib/mag_ellipsoid.h): the truth is compared after the same normalisation,
/// trace(A) = 3, which scales the true field magnitude by 3 / trace(A_true).
struct CalibrationErrors {
  double hard_iron_rel = 0.0;  ///< |b − b_true| / F_true
  double soft_iron_rel = 0.0;  ///< ‖A − A_true,n‖_F / ‖A_true,n‖_F
  double field_rel = 0.0;      ///< |F − F_true,n| / F_true,n
  double rotation_deg = 0.0;   ///< angle of q_imu_mag against the truth
  double dip_deg = 0.0;        ///< |dip − dip_true|
  double gyro_bias_dps = 0.0;  ///< |b_g − b_g,true|, °/s
  /// Calibrated field direction against the truly calibrated one (the calibration's error),
  /// rms over the clean samples.
  double direction_rms_deg = 0.0;
  /// ... against the true local field (truth.csv mag_true_*): sensor noise included, whose
  /// floor is what the true calibration itself scores (direction_floor_deg).
  double direction_vs_field_deg = 0.0;
  double direction_floor_deg = 0.0;
  double norm_spread = 0.0;  ///< std/mean of the calibrated norm, clean samples
};

CalibrationErrors CompareCalibration(const Calibration& est, const sim::SimOutput& sim);

/// Disturbs 10 % of the log's magnetometer samples: ten blocks, each 1 % of the log, with a
/// constant extra field of 0.3 F in a random direction (a magnet or iron near the sensor),
/// flagged in truth's mag_disturbed. Deterministic in `seed`.
void DisturbTenPercent(uint64_t seed, sim::SimOutput* sim);

/// One line of the errors, e.g. "hard iron 0.0160 % of F, soft iron ...".
std::string FormatCalibrationErrors(const CalibrationErrors& e);

}  // namespace mimu::eval

#endif  // MIMU_EVAL_CALIBRATION_SCORING_H_
