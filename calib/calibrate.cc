#include "calib/calibrate.h"

#include "core/error.h"

namespace mimu::calib {

CalibrationResult CalibrateFromLog(const ImuLog& raw, const CalibrateOptions& options,
                                   const CalibrateParams& params) {
  raw.Validate("calibrate");
  if (!options.magnetometer && !options.gyroscope) {
    throw Error("calibrate: nothing to estimate (both the magnetometer and the gyroscope are off)");
  }
  CalibrationResult out;
  // The gyro first: it is cheap, and its refusal should not wait for the magnetometer fit.
  if (options.gyroscope) {
    out.gyro = EstimateGyroBias(raw, params.static_poses);
    out.calibration.gyr_bias = out.gyro->bias;
  }
  if (options.accelerometer) {
    out.acc = FitAccelerometerStatic(raw, params.static_poses, params.accelerometer);
    if (out.acc->ok) {
      out.calibration.acc_bias = out.acc->bias;
      out.calibration.acc_scale = out.acc->scale;
    }
  }
  if (options.gyroscope && options.gyro_scale) {
    const MatX3 acc = (raw.acc.rowwise() - out.calibration.acc_bias.transpose()) *
                      out.calibration.acc_scale.transpose();
    out.gyro_scale = FitGyroScale(raw, acc, out.calibration.gyr_bias, params.static_poses,
                                  params.gyroscope_scale);
    if (out.gyro_scale->ok) out.calibration.gyr_scale = out.gyro_scale->scale;
  }
  if (options.magnetometer) {
    // The dip residuals' up directions from the calibrated accelerometer.
    ImuLog log = raw;
    log.acc = (raw.acc.rowwise() - out.calibration.acc_bias.transpose()) *
              out.calibration.acc_scale.transpose();
    const bool segments = options.hard_iron_segments == HardIronSegmentsMode::kAuto;
    if (!segments) {
      out.mag = FitMagnetometer(log, options.mag_fit, params.magnetometer);
    } else {
      // The single fit first; when it is refused the segmentation may still determine the
      // magnetometer (a magnet attached for part of the log), else its refusal stands.
      std::string refusal;
      try {
        out.mag = FitMagnetometer(log, options.mag_fit, params.magnetometer);
      } catch (const Error& e) {
        refusal = e.what();
      }
      out.segments = FitHardIronSegments(log, out.calibration.gyr_bias, out.calibration.gyr_scale,
                                         out.mag ? &*out.mag : nullptr, options.mag_fit,
                                         params.magnetometer, params.hard_iron_segments);
      if (!out.segments->used && !out.mag) throw Error(refusal);
      if (out.segments->used) {
        out.mag = out.segments->shared;
        for (const HardIronSegmentFit& s : out.segments->segments) {
          out.calibration.mag_hard_iron_segments.push_back({s.t_start_s, s.t_end_s, s.hard_iron});
        }
      }
    }
    Calibration& c = out.calibration;
    c.mag_hard_iron = out.mag->hard_iron;
    c.mag_soft_iron = out.mag->soft_iron;
    c.q_imu_mag = out.mag->q_imu_mag;
    c.field_magnitude = out.mag->field_magnitude;
    c.dip_deg = out.mag->dip_known ? out.mag->dip_deg : 0.0;
  }
  return out;
}

}  // namespace mimu::calib
