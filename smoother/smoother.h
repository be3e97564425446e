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
// Why knots every 40 ms (25 Hz) rather than every sample: the gyro between knots is integrated
// exactly (preintegration, relinearised at the current bias each outer iteration) and the
// output is re-integrated at every sample, so a knot only needs to be dense enough for the
// accelerometer and magnetometer corrections, which act at well below 5 Hz. On BROAD, 25 Hz
// and 50 Hz knots gave the same mean RMSE (1.37° total) at half the solve time; a knot per
// sample is 11x larger for no gain.
#ifndef MIMU_SMOOTHER_SMOOTHER_H_
#define MIMU_SMOOTHER_SMOOTHER_H_

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/types.h"

namespace mimu::smoother {

/// How the magnetometer enters the problem.
enum class MagMode {
  kOff,          ///< 6-axis: no magnetometer (heading gauge pinned at the first knot).
  kFull,         ///< full field vector in the earth frame: corrects heading and tilt.
  kHeadingOnly,  ///< corrects heading only, never roll and pitch (Fan et al. 2018, Sec. 2.1).
};

struct SmootherParams {
  // --- Discretisation ---
  /// Target knot rate, Hz (default 25). The knot interval is round(rate / knot_rate_hz)
  /// samples, at least 1 (11 at BROAD's 285.7 Hz, 4 at 100 Hz).
  double knot_rate_hz = 25.0;
  /// Length of one gyro-bias segment, s (default 1).
  double bias_segment_s = 1.0;

  // --- Sensor noise (continuous-time densities) ---
  /// Gyro white-noise density, rad/s/√Hz (default 0.005 rad/s/√Hz, loose to absorb
  /// unmodelled gyro errors; MTw-class datasheet noise is ~0.0002).
  double gyr_noise_density = 0.005;
  /// Relative gyro rate error (scale-factor/misalignment not modelled), unitless (default
  /// 0.005): per-sample rotation std grows by this fraction of |ω|·dt.
  double gyr_rate_error = 0.005;
  /// Gyro-bias random walk, rad/s/√s (default 1e-4).
  double gyr_bias_random_walk = 1e-4;
  /// Prior std of the initial gyro bias around the initialisation estimate, rad/s
  /// (default 0.05).
  double gyr_bias_prior_sigma = 0.05;
  /// Estimate a gyro scale-factor/misalignment matrix S jointly (ω_corr = ω + S ω − b) with
  /// a zero-mean prior of this std per entry, unitless (0 disables; e.g. 0.003).
  double gyr_scale_prior_sigma = 0.0;
  /// Accelerometer noise density for the velocity increments, m/s²/√Hz (default 0.05, loose
  /// for unmodelled accelerometer errors).
  double acc_noise_density = 0.05;
  /// Accelerometer sample timing: false (default) = each sample is the mean specific force over
  /// its gyro interval (t_{k-1}, t_k] (what an IMU's decimation filter delivers), true = a
  /// point sample at t_k (the simulator's model). On BROAD the mean model scored 1.31° vs
  /// 1.34° mean total; on the simulator the point model is exact.
  bool acc_at_sample_time = false;
  /// Velocity prior: zero-mean with this std, m/s (default 0.5)...
  double velocity_sigma = 0.5;
  /// ...and this correlation time, s (default 1): the prior's information per knot is
  /// Δt_knot / (velocity_sigma² · velocity_corr_time_s).
  double velocity_corr_time_s = 1.0;
  /// Huber scale of the velocity prior, in standard deviations (default 3).
  double velocity_huber = 3.0;
  /// Magnetometer error std per sample, relative to the field magnitude (default 0.3). Far
  /// above white noise on purpose: residual soft-iron and spatial field variation make the
  /// magnetometer heading wrong by degrees in ways that are correlated in time, so it should
  /// only correct the gyro's slow heading drift. On BROAD, 0.02 gave 1.6° mean heading RMSE,
  /// 0.3 gave 1.2°.
  double mag_noise_rel = 0.3;
  /// Cauchy scale of the magnetometer residual, in standard deviations (default 2).
  double mag_cauchy = 2.0;

  // --- Magnetometer ---
  /// Magnetometer latency behind the gyro (smoother/mag_delay.h): estimated from the log
  /// (default) within ±mag_delay_max_s, s (default 0.05), or given as mag_delay_s, s (positive:
  /// the magnetometer lags), and compensated by reading the magnetometer that much later. On
  /// BROAD the estimate is 11.1–14.5 ms on 13 of the 14 trials (none on 14, a slow translation
  /// with too little rotation); together with the heading test in fast motion that it makes
  /// possible (mag_heading_check_max_rate) the mean total RMSE goes 1.32° → 1.24°.
  bool estimate_mag_delay = true;
  double mag_delay_s = 0.0;
  double mag_delay_max_s = 0.05;
  /// Default heading-only: on BROAD the full-vector factor cost 0.3° mean inclination.
  MagMode mag_mode = MagMode::kHeadingOnly;
  /// Estimate a hard-iron offset jointly: the clean knots' magnetometer residual becomes the
  /// full field vector against the tilt that gyro and accelerometer give, still wrapped so that
  /// it moves only heading (HeadingOnlyJacobian), so hard iron, field magnitude and dip see all
  /// three components and roll and pitch none. Started from a sphere fit of the readings
  /// (calib/mag_sphere.h) when the fit is trustworthy (coverage, at least half the readings
  /// kept), else from zero, with a prior of std mag_hard_iron_prior_rel · |field| around that
  /// start. Default off: on BROAD's calibrated sensor it trades against lab field gradients
  /// (forced on all 14 files: mean total 1.54° against 1.22° off; translation trials 16 and 18
  /// 3.4° against 0.6–0.7°), though it takes phone trial 27 from 6.2° to 2.1°.
  bool estimate_hard_iron = false;
  double mag_hard_iron_prior_rel = 0.05;
  /// With the joint hard iron (and implying it), also a soft iron: the readings corrected as
  /// A (m − b) with A = I + S, S symmetric and trace-free (its isotropic part is the field
  /// magnitude's), prior std mag_soft_iron_prior_sigma on each of its 5 parameters (S_xx, S_yy,
  /// S_xy, S_xz, S_yz) around zero. Switched on only when the field directions (sensor frame)
  /// of the knots that pass the magnitude test and are not at rest cover the sphere to at least
  /// mag_soft_iron_min_coverage (calib::DirectionCoverage; 1/3 uniform, 0 for one axis): on a
  /// static or barely rotating log the soft iron absorbs slow disturbances instead (simulated
  /// test D forced without the check: yaw 0.02° → 7–9°). Not applied inside compensated segments
  /// (mag_segment_hard_iron). Default off: forced on BROAD's 14 files it switches on for 6
  /// (02, 05, 09, 29, 31, 33; coverage 0.05–0.14, the translation and phone trials ≤ 0.005), and
  /// the mean total is 1.51° (1.54° with the hard iron alone, 1.22° with neither).
  bool estimate_soft_iron = false;
  double mag_soft_iron_prior_sigma = 0.05;
  double mag_soft_iron_min_coverage = 0.05;
  /// Opt-in automatic switch (default 0 = off): unforced, the joint hard iron is switched on
  /// when the sphere fit of the readings is trustworthy (calib::SphereFitParams: coverage, at
  /// least half the readings kept), holds 90 % of the readings and a fifth of them more than
  /// the zero-centred sphere does, and its centre lies further than this fraction of the field
  /// magnitude from zero (e.g. 0.05): the magnetometer looks uncalibrated. Off by default
  /// because it can be wrong both ways (measured on simulated test A, calibrated log plus a
  /// known offset): a magnet of 0.1 |F| attached for 50 of 80 s switched it on with a compromise
  /// centre (yaw 5.0° against 0.1° off); offsets of 8–12 % of |F| may not switch it on, since
  /// how many readings the zero-centred sphere keeps depends on the motion. (The fit sees the
  /// readings thinned by direction, so that rests count about once.) On BROAD's 14 files it would
  /// not switch (the fit passes on 02, 05 and 29 with centres of 1.2–1.4 % of |F|); on simulated
  /// raw logs the centres are 17–22 %.
  double mag_auto_hard_iron_rel = 0.0;
  /// Unless forced, the hard iron is estimated when the coverage of the clean moving knots'
  /// field directions (sensor frame; calib::DirectionCoverage: 1/3 for uniform coverage of the
  /// sphere, 0 for rotation about one axis) reaches this after the first solve (0 disables).
  double mag_hard_iron_min_coverage = 0.0;
  /// Compensate disturbed stretches that behave like a magnet attached to the sensor (a
  /// constant sensor-frame offset) with their own hard iron, fitted by least squares; a
  /// stretch of at least mag_segment_min_s, s, whose knots fit within mag_segment_fit_rel of
  /// the field magnitude (at least half of them) is used again (default off: on BROAD it
  /// helped 16, 18 and 33 but cost 35 and the stationary-magnet trials; 5 s, 0.08).
  bool mag_segment_hard_iron = false;
  double mag_segment_min_s = 5.0;
  double mag_segment_fit_rel = 0.08;
  /// Disturbance detection: a knot is disturbed when its field magnitude deviates from the
  /// reference by more than mag_norm_threshold_rel (default 0.1, VQF's magnitude threshold), or
  /// its dip by more than mag_dip_threshold_deg (default 5). The magnitude test can be that loose
  /// because the heading test (below) checks what matters for heading directly, in slow and
  /// fast motion alike: on BROAD 0.05 gave 1.24° mean total with the fast-translation trials
  /// 16/18 at VQF + 0.23/0.29°, 0.1 gives 1.22° with them at + 0.02/0.04°.
  double mag_norm_threshold_rel = 0.1;
  double mag_dip_threshold_deg = 5.0;
  /// Hysteresis: a disturbance ends only once the deviations fall below this fraction of
  /// the thresholds (default 0.6).
  double mag_hysteresis = 0.6;
  /// Soft down-weighting of knots below the thresholds, after Fan et al. 2018, Sec. 5.2 ("rely
  /// more on the gyroscope ... when the magnetic disturbance is hard to reject"): the heading
  /// factor's information is divided by 1 + (mag_soft_weight · score)², score = deviation /
  /// threshold (0 disables). Default 2: on BROAD 1.36° → 1.32° mean total (1: 1.33, 4: 1.33).
  double mag_soft_weight = 2.0;
  /// Disturbances shorter than this are still rejected; clean gaps between disturbances
  /// shorter than this are treated as disturbed, s (default 1.0). Also a margin added on both
  /// sides of each disturbance.
  double mag_min_clean_s = 1.0;
  double mag_margin_s = 0.5;
  /// Heading consistency: after a solve, a knot whose field heading differs from the
  /// reference window's by more than this is disturbed, deg (default 5).
  double mag_heading_threshold_deg = 5.0;
  /// The heading test applies only where the mean gyro rate over ±1 s is below this, rad/s
  /// (default 3 ≈ 170°/s). With the magnetometer latency compensated the field heading follows
  /// the gyro in fast motion too (on BROAD 16, |ω| > 2 rad/s, the magnetometer's heading
  /// spread against the optical reference is 8.2° as recorded, 3.1° read 4 samples later);
  /// faster than this, gyro scale errors and the averaging within a
  /// knot make clean data fail. On BROAD, mean total: 0.35 (the paper's 20°/s static/dynamic
  /// split, Sec. 3.1) 1.30°, 1.5 1.28°, 2.5–4 1.25–1.26°, no limit 1.28° (29: 1.22° → 1.56°).
  double mag_heading_check_max_rate = 3.0;
  /// The reference field (magnitude, dip, heading) is what the magnetometer reads during the
  /// first ref_window_s seconds, assumed clean as in the paper's protocol (Sec. 3), s.
  double ref_window_s = 10.0;
  /// Reference field: the median over the reference window unless nonzero values are given
  /// (field magnitude in magnetometer units, dip in degrees).
  double ref_field_magnitude = 0.0;
  double ref_dip_deg = 0.0;

  // --- Accelerometer ---
  /// Estimate a constant accelerometer bias jointly (prior std, m/s²; 0 disables).
  double acc_bias_prior_sigma = 0.0;
  /// External-acceleration flag threshold, m/s² (default 1.0) on the low-passed
  /// |R a + g_E| (the acceleration-disturbance output flag).
  double acc_disturbance_threshold = 1.0;

  // --- Rest ---
  /// Zero-rotation factors during detected rest (core/signal DetectStaticIntervals: gyro norm
  /// below rest_gyr_threshold, rad/s, accelerometer variance below rest_acc_var_max, (m/s²)²,
  /// for at least rest_min_duration_s).
  bool use_rest = true;
  double rest_gyr_threshold = 0.05;
  double rest_acc_var_max = 0.05;
  double rest_min_duration_s = 1.0;
  /// Detected rest intervals are shortened by this at both ends, s (default 0.25).
  double rest_margin_s = 0.25;
  /// Std of the relative rotation between knots during rest, rad (default 2e-4).
  double rest_sigma = 2e-4;

  // --- Solver ---
  int max_iterations = 30;
  /// Iteration cap of the solves before the last, which only feed the disturbance detector.
  int detection_iterations = 30;
  int num_threads = 2;
  /// Number of solves: the first with all magnetometer factors (robust), then detection,
  /// then re-solves without the disturbed ones (default 2).
  int outer_iterations = 2;
  /// Initialisation filter (a filters::MakeFilter method name), default "mahony".
  std::string init_filter = "mahony";
  /// Compute the per-knot 3x3 orientation covariance: the marginals of the linearised problem
  /// at the solution, by selected inversion (smoother/covariance.h), linear in the length. On
  /// top of the smoothing: BROAD trial 07 (52 518 samples) about 0.1 s (ceres::Covariance, the
  /// same values to 2e-11: 5 s, and quadratic); a 1 h log at 100 Hz 2–9 s (noisy VM) and 330 MB
  /// (peak 1.2 GB). As good as the noise model: with the loose defaults it overstates the error
  /// (simulated A, E60: mean normalised squared error 0.06–0.11 against 3); with the
  /// simulator's true noise the tilt part is consistent to within a factor of 2
  /// (tests/smoother/sim_test.cc).
  bool compute_covariance = false;
  bool verbose = false;

  /// Reads overrides from JSON (keys = field names; mag_mode in {"off","full","heading"}).
  /// Throws mimu::Error on unknown keys or wrong types.
  static SmootherParams FromJson(const nlohmann::json& j, const std::string& source);
  /// Throws mimu::Error (prefixed by `source`, naming the key and its allowed range) when a
  /// value is out of range. FromJson() and Smooth() call it.
  void Validate(const std::string& source) const;
  nlohmann::json ToJson() const;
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
  /// forced (estimate_hard_iron) and the fit is trustworthy, or switched on by
  /// mag_auto_hard_iron_rel; else zero (also when mag_hard_iron_min_coverage switched it on).
  Vec3 hard_iron_start = Vec3::Zero();
  /// The joint hard iron was switched on by mag_auto_hard_iron_rel (not forced).
  bool hard_iron_auto = false;
  /// The soft-iron correction A applied as A (m − b) (identity unless estimate_soft_iron and the
  /// coverage check switched it on).
  Mat3 soft_iron = Mat3::Identity();
  bool soft_iron_estimated = false;
  double mag_direction_coverage = 0.0;  ///< see mag_hard_iron_min_coverage, ..._soft_iron_...
  Vec3 acc_bias = Vec3::Zero();
  Mat3 gyr_scale = Mat3::Zero();     ///< estimated S (zero unless gyr_scale_prior_sigma > 0)
  double mag_delay_s = 0.0;          ///< magnetometer latency compensated, s
  bool mag_delay_estimated = false;  ///< the latency was estimated from this log
  double mag_rejected_fraction = 0.0;
  double acc_disturbed_fraction = 0.0;
  double rest_fraction = 0.0;
  std::string brief_report;  ///< Ceres BriefReport of the last solve
  nlohmann::json ToJson() const;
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
