// Aligned scoring (issue 14): an estimate scored after removing what only the reference can
// show, beside the as-given figures (which stay the default and comparable with published
// BROAD numbers). First the IMU's lag behind the reference, from the gyro against the
// reference's rates (calib/time_offset.h: the alignment's body/time fit), by reading the
// reference at t − lag; then the constant earth-frame and sensor-frame rotations that best fit
// the estimate to that reference over the mask (calib::FitConstantRotations), removed from the
// estimate. This is the procedure of ../shared/broad/README.md's "reference aligned" table.
#ifndef MIMU_EVAL_ALIGNED_SCORING_H_
#define MIMU_EVAL_ALIGNED_SCORING_H_

#include <string>

#include "calib/alignment.h"
#include "calib/time_offset.h"
#include "core/types.h"
#include "eval/metrics.h"

namespace mimu::eval {

/// The IMU's lag behind a reference and the reference read at t − lag.
struct ReferenceAtLag {
  calib::TimeOffsetEstimate lag;  ///< the IMU's lag behind the reference
  Trajectory reference;           ///< `source` read at t − lag, on the reference's t
};

/// The lag from `imu`'s gyro against `reference` (on the IMU's timestamps, within 1e-6 s)
/// over the samples where `mask` is finite and nonzero (empty: all), and `source` (the
/// reference as read, any timestamps; gaps stay gaps, extra columns carried) resampled at
/// t − lag: one interpolation from the original samples. Throws mimu::Error naming `name`
/// when no lag can be estimated.
ReferenceAtLag ReadReferenceAtImuLag(const ImuLog& imu, const Trajectory& reference,
                                     const Trajectory& source, const VecX& mask,
                                     const std::string& name);

struct ScoringAlignment {
  calib::TimeOffsetEstimate lag;  ///< the IMU's lag behind the reference
  Trajectory reference;           ///< the reference read at t − lag, on the estimate's t
  calib::ConstantRotations fit;   ///< fit.corrected: the estimate with the rotations removed
};

/// ReadReferenceAtImuLag, then the constant rotations of `estimate` (on the same timestamps)
/// against the reference at the lag over the mask.
ScoringAlignment AlignForScoring(const ImuLog& imu, const Trajectory& estimate,
                                 const Trajectory& reference, const Trajectory& source,
                                 const VecX& mask, const std::string& name);

/// What `mimu score` (and the Python `score`) is asked: an estimate against a reference as read.
struct ScoreRequest {
  Trajectory estimate;
  Trajectory reference;         ///< any timestamps: resampled onto the estimate's (slerp)
  const ImuLog* imu = nullptr;  ///< optional; on the estimate's timestamps within 1e-9 s
  std::string estimate_name, reference_name, imu_name;  ///< for messages
  std::string mask = "auto";                            ///< auto | movement | all
  bool remove_heading_offset = false;
  bool remove_time_offset = false;
  bool aligned = false;
  /// Option names in messages: "--remove-time-offset" (CLI) or "remove_time_offset" (Python).
  bool python_names = false;
};

/// The metrics of a ScoreRequest: the reference resampled onto the estimate, the movement mask
/// (auto: when the reference has the column), the lag (and with `aligned` the constant
/// rotations) removed on request, ω from the IMU's gyro when given, else from the reference.
/// Throws mimu::Error on a bad mask name, an IMU log off the estimate's timestamps, a lag asked
/// for without the IMU, or nothing to score.
OrientationMetrics ScoreEstimate(const ScoreRequest& request);

}  // namespace mimu::eval

#endif  // MIMU_EVAL_ALIGNED_SCORING_H_
