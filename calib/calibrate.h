// Calibration from a log (`mimu calibrate`): the magnetometer fit (mag_ellipsoid.h) and the
// gyroscope bias (gyro_bias.h) together, as one Calibration (core/types.h) with diagnostics.
// The accelerometer's bias and symmetric scale come from the static poses when the log has enough
// of them (acc_static.h); they then also correct the up directions of the magnetometer's dip
// residuals. The gyroscope scale and misalignment (opt-in, CalibrateOptions::gyro_scale) come
// from the rotations between the static poses when the log has enough of them (gyro_scale.h);
// otherwise the scale stays the identity and the result says why.
#ifndef MIMU_CALIB_CALIBRATE_H_
#define MIMU_CALIB_CALIBRATE_H_

#include <optional>

#include "calib/acc_static.h"
#include "calib/gyro_bias.h"
#include "calib/gyro_scale.h"
#include "calib/hard_iron_segments.h"
#include "calib/mag_ellipsoid.h"
#include "core/params.h"
#include "core/signal.h"
#include "core/types.h"

namespace mimu::calib {

/// The calibration tool's parameters (JSON via `mimu calibrate --params`, read strictly).
struct CalibrateParams {
  StaticPoseParams static_poses;
  MagFitParams magnetometer;
  GyroScaleParams gyroscope_scale;
  AccStaticParams accelerometer;
  HardIronSegmentParams hard_iron_segments;

  template <class V>
  void Visit(V& v) {
    v.Section("static_poses", &static_poses);
    v.Section("magnetometer", &magnetometer);
    v.Section("gyroscope_scale", &gyroscope_scale);
    v.Section("accelerometer", &accelerometer);
    v.Section("hard_iron_segments", &hard_iron_segments);
  }
};

/// What to estimate (the command line's choices, not tuning).
struct CalibrateOptions {
  MagFitType mag_fit = MagFitType::kAuto;
  bool magnetometer = true;   ///< false: --no-mag
  bool gyroscope = true;      ///< false: --no-gyro
  bool accelerometer = true;  ///< false: --no-acc (else fitted when the static poses allow)
  /// true: --gyro-scale. Off by default: with a MEMS gyro's 0.1 % scale errors the fit is
  /// limited by the accelerometer's misalignment against the gyro and barely beats the
  /// identity (docs/tuning.md, Calibration).
  bool gyro_scale = false;
  /// --hard-iron-segments. auto by default: it adds segments only on evidence (change points
  /// beyond their standard errors and a norm spread the segments lower), and leaves the
  /// undisturbed BROAD trials and the simulated routine as they were (docs/tuning.md).
  HardIronSegmentsMode hard_iron_segments = HardIronSegmentsMode::kAuto;
};

struct CalibrationResult {
  Calibration calibration;                 ///< the correction; identity/zero where not estimated
  std::optional<MagFit> mag;               ///< when the magnetometer was fitted
  std::optional<GyroBiasEstimate> gyro;    ///< when the gyro bias was estimated
  std::optional<AccStaticFit> acc;         ///< when tried (acc->ok: applied)
  std::optional<GyroScaleFit> gyro_scale;  ///< when tried (gyro_scale->ok: applied)
  /// When tried (segments auto and the magnetometer fitted). segments->used: the calibration
  /// holds the segments, and `mag` is the shared (best-determined) segment's fit.
  std::optional<HardIronSegmentation> segments;
};

/// Throws mimu::Error (the refusal of the part that failed, see FitMagnetometer and
/// EstimateGyroBias) when something asked for cannot be determined; also when nothing is
/// asked for. `raw` is validated first.
CalibrationResult CalibrateFromLog(const ImuLog& raw, const CalibrateOptions& options,
                                   const CalibrateParams& params = {});

}  // namespace mimu::calib

#endif  // MIMU_CALIB_CALIBRATE_H_
