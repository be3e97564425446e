// The batch smoother: an offline maximum-a-posteriori estimate of the orientation trajectory,
// the gyro bias and magnetic disturbance over a whole IMU log, solved with Ceres.
//
// Model (see smoother/factors.h for each residual's derivation):
//   states   q_ES at knots every `knot_interval` samples (quaternion manifold), earth-frame
//            velocity at knots (so external accelerations integrate to bounded velocity changes
//            instead of tilting the estimate), gyro bias piecewise constant per segment with a
//            random-walk prior, and globals: reference field (magnitude, dip), optional
//            magnetometer hard iron and accelerometer bias.
//   factors  preintegrated gyro rotation between knots with first-order bias correction;
//            preintegrated velocity increments (accelerometer); a weak zero-mean velocity prior;
//            magnetometer (full vector or heading-only, Cauchy loss, disturbed stretches removed
//            by a detector with hysteresis); zero rotation during detected rest; bias random
//            walk; priors on the optional calibration parameters.
//   before   the magnetometer's latency behind the gyro is estimated from the log and
//            compensated (smoother/mag_delay.h).
//
// Parameters: smoother/params.h. Stages: smoother/stages.h (internal), run in order by Smooth().
#ifndef MIMU_SMOOTHER_SMOOTHER_H_
#define MIMU_SMOOTHER_SMOOTHER_H_

#include <string>
#include <vector>

#include "core/types.h"
#include "smoother/params.h"
#include "smoother/self_calibration.h"

namespace mimu::smoother {

/// Wall time of Smooth()'s stages (smoother/stages.h), s; they add up to total_time_s less the
/// input checks. Reading and writing files is the caller's (apps/smooth.cc, bench/smoother).
struct StageTimes {
  /// The held-out test, and for an uncalibrated log the 6-axis pass and the fit
  /// (smoother/self_calibration.h).
  double self_calibration = 0.0;
  double prepare_magnetometer = 0.0;  ///< sphere fit (when asked), latency estimate and shift
  double initialise = 0.0;            ///< knots (Discretise) and the init filter pass
  double rest = 0.0;                  ///< rest detection
  double preintegration = 0.0;        ///< all preintegration passes (one per solve)
  double init_magnetometer = 0.0;     ///< reference field, first disturbance mask
  double build_problem = 0.0;         ///< building the Ceres problems and destroying them
  double solve = 0.0;                 ///< the Ceres solves (and the covariance, when asked)
  double detect_disturbances = 0.0;   ///< the detector between solves
  double result = 0.0;                ///< per-sample trajectory and summary (MakeResult)

  template <class V>
  void Visit(V& v) {
    v("self_calibration", &self_calibration);
    v("prepare_magnetometer", &prepare_magnetometer);
    v("initialise", &initialise);
    v("rest", &rest);
    v("preintegration", &preintegration);
    v("init_magnetometer", &init_magnetometer);
    v("build_problem", &build_problem);
    v("solve", &solve);
    v("detect_disturbances", &detect_disturbances);
    v("result", &result);
  }
};

struct SmootherSummary {
  bool usable = false;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  int iterations = 0;  ///< summed over outer iterations
  double solve_time_s = 0.0;
  double total_time_s = 0.0;
  int num_knots = 0;
  int knot_interval = 0;
  double field_magnitude = 0.0;
  double dip_deg = 0.0;
  Vec3 hard_iron = Vec3::Zero();
  bool hard_iron_estimated = false;
  /// Start of the joint hard iron: the sphere fit of the readings when the joint estimate is
  /// forced (hard_iron.policy "estimate" or the soft iron) and the fit is trustworthy, or
  /// switched on by the "auto_sphere" policy; else zero (also under "auto_coverage").
  Vec3 hard_iron_start = Vec3::Zero();
  /// The joint hard iron was switched on by the "auto_sphere" policy (not forced).
  bool hard_iron_auto = false;
  /// The soft-iron correction A applied as A (m − b) (identity unless soft_iron.estimate and the
  /// coverage check switched it on).
  Mat3 soft_iron = Mat3::Identity();
  bool soft_iron_estimated = false;
  double mag_direction_coverage = 0.0;  ///< calib::DirectionCoverage of clean moving knots
  Vec3 acc_bias = Vec3::Zero();
  Mat3 gyr_scale = Mat3::Zero();  ///< estimated S (zero unless gyroscope.scale_prior_sigma is set)
  /// The reference field came from the start window (else from the dominant field:
  /// magnetometer.reference.source "auto" found the start disturbed).
  bool reference_from_start = true;
  /// Orientations (10° bins) that see the start window's field and the dominant field.
  int reference_start_directions = 0;
  int reference_dominant_directions = 0;
  double mag_delay_s = 0.0;          ///< magnetometer latency compensated, s
  bool mag_delay_estimated = false;  ///< the latency was estimated from this log
  double mag_rejected_fraction = 0.0;
  double acc_disturbed_fraction = 0.0;
  double rest_fraction = 0.0;
  std::string brief_report;  ///< Ceres BriefReport of the last solve
  /// Whether the magnetometer was calibrated from the log first, and the evidence
  /// (smoother/self_calibration.h).
  SelfCalibrationReport self_calibration;
  StageTimes stage_times;  ///< where total_time_s went

  /// The summary JSON's keys (data/README.md), written with io::WriteParams.
  template <class V>
  void Visit(V& v) {
    v("usable", &usable);
    v("initial_cost", &initial_cost);
    v("final_cost", &final_cost);
    v("iterations", &iterations);
    v("solve_time_s", &solve_time_s);
    v("total_time_s", &total_time_s);
    v("num_knots", &num_knots);
    v("knot_interval_samples", &knot_interval);
    v("field_magnitude", &field_magnitude);
    v("dip_deg", &dip_deg);
    v("hard_iron", &hard_iron);
    v("hard_iron_estimated", &hard_iron_estimated);
    v("hard_iron_start", &hard_iron_start);
    v("hard_iron_auto", &hard_iron_auto);
    v("soft_iron", &soft_iron);
    v("soft_iron_estimated", &soft_iron_estimated);
    v("mag_direction_coverage", &mag_direction_coverage);
    v("acc_bias", &acc_bias);
    v("gyr_scale", &gyr_scale);
    v("mag_rejected_fraction", &mag_rejected_fraction);
    v("acc_disturbed_fraction", &acc_disturbed_fraction);
    v("rest_fraction", &rest_fraction);
    v("reference_from_start", &reference_from_start);
    v("reference_start_directions", &reference_start_directions);
    v("reference_dominant_directions", &reference_dominant_directions);
    v("mag_delay_s", &mag_delay_s);
    v("mag_delay_estimated", &mag_delay_estimated);
    v("ceres_brief_report", &brief_report);
    v.Section("self_calibration", &self_calibration);
    v.Section("stage_times", &stage_times);
  }
};

struct SmootherResult {
  /// q_ES at every IMU sample (q_k after gyro sample k), gyr_bias, and extra columns
  /// mag_disturbed (1 = disturbed, rejected or compensated), mag_compensated (1 = used with
  /// a segment hard iron), acc_disturbed, rest.
  Trajectory trajectory;
  SmootherSummary summary;
  /// Knot times and, if requested (compute_covariance), the 3x3 marginal covariance of each
  /// knot's orientation error as an earth-frame rotation vector, rad² (empty when not
  /// requested or when Ceres finds the problem rank-deficient).
  VecX knot_t;
  std::vector<Mat3> knot_covariance;
};

/// Smooths a calibrated log. Throws mimu::Error on logs that are too short or invalid.
SmootherResult Smooth(const ImuLog& log, const SmootherParams& params = {});

}  // namespace mimu::smoother

#endif  // MIMU_SMOOTHER_SMOOTHER_H_
