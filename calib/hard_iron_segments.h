// Hard-iron segments: a magnet or ferromagnetic part fixed to the IMU for a while is a new hard
// iron for that while, so the hard iron is piecewise constant in time. This finds where it
// changes from the log itself and fits one hard iron per stretch (core/types.h
// MagHardIronSegment), the soft iron and R_imu_mag shared.
//
// Physics (Troni & Whitcomb 2013, "Adaptive estimation of measurement bias in three-dimensional
// field sensors with angular-rate sensors", J. Field Robotics: the field sensor's kinematics,
// linear in the bias, and its estimation from the angular rate): for a constant
// earth-frame field h and a constant sensor-frame offset c, u(t) − c = R(t)ᵀ h, hence
// du/dt = −ω × (u − c). Used here in its exact discrete form over a lag of L samples,
//   u_{k+L} − ΔR_kᵀ u_k = (I − ΔR_kᵀ) c,   ΔR_k = R_kᵀ R_{k+L} from the gyro alone,
// which is linear in c; over a window that turns about two or more axes c follows by linear least
// squares, even where the field directions cover little of the sphere. u = T · m_raw with
// T = R_imu_mag · A (the gyro measures ω in the IMU frame), c = T · b. T comes from the same
// equation with an offset per window (linear in T and the offsets; the offsets eliminated, T the
// smallest eigenvector), which a hard-iron step does not bend, where the log determines it; else
// the single fit's R_imu_mag · A; else the identity (R_imu_mag = I: BROAD's gyro and
// magnetometer are one chip's axes).
//
// Change points: binary segmentation of the per-window estimates. Only windows whose standard
// errors are below the smallest step of interest take part (at rest a window says nothing). A
// split is kept when the information-weighted means on its two sides differ by more than their
// standard errors allow (χ²₃ at a false-alarm probability per log, Bonferroni over the windows),
// with the windows' standard errors scaled by the ratio of their consecutive differences'
// scatter to the scatter those errors predict (their own noise and model error, not a constant
// tuned on any data set), and when the step is larger than a hard iron the norm fit's robust
// loss would absorb; then undone where the two sides' own offsets do not lower the field norm's
// spread clearly (a drift of the estimates, not a step). Each boundary is placed to the sample by
// the norm residuals of the two offsets, and the samples neither explains around it are the
// transient (the handling while the magnet is attached or removed). Before the first and after
// the last segment the offset extends as far as it explains the norm; a remaining stretch that
// another segment's hard iron explains (the sensor at rest before the magnet is attached) gets
// that hard iron.
//
// Per segment: the magnetometer fit of the type asked for where it is determined, the richest
// (then the longest) shared: its soft iron and R_imu_mag (or those of T, whichever leaves the
// smaller norm spread over the segments); F is the median of the segments' own. Each segment's hard
// iron then by the identity norm fit on A·m, or where that is refused (coverage) by the sphere fit
// with the radius F known (mag_sphere.h FitSphereKnownRadius: the earth field is the same with a
// magnet attached) from the gyro-aided start, or by the gyro-aided estimate itself; a segment
// none of them determines within max_gyro_aided_std_rel is refused.
#ifndef MIMU_CALIB_HARD_IRON_SEGMENTS_H_
#define MIMU_CALIB_HARD_IRON_SEGMENTS_H_

#include <string>
#include <vector>

#include "calib/mag_ellipsoid.h"
#include "core/params.h"
#include "core/types.h"

namespace mimu::calib {

/// Whether `mimu calibrate` may give the magnetometer a hard iron per time segment.
enum class HardIronSegmentsMode {
  kOff,   ///< one hard iron for the whole log
  kAuto,  ///< segments only when change points are found and the per-segment fit explains the
          ///< field norm better than the single fit
};
io::Choices<HardIronSegmentsMode> HardIronSegmentsModeChoices();
const char* HardIronSegmentsModeName(HardIronSegmentsMode mode);

struct HardIronSegmentParams {
  /// Lag of the gyro-aided difference u_{k+L} − ΔRᵀ u_k (s); default 0.25: at 1 rad/s a turn
  /// of 0.25 rad, enough to lift the difference above the magnetometer noise, while the gyro's
  /// bias error over it (0.01 rad/s · 0.25 s · 50 µT ≈ 0.1 µT) stays below that noise.
  double lag_s = 0.25;
  /// Length of the windows with one gyro-aided estimate each (s); default 3: with 100–300 Hz
  /// readings several hundred differences each, and short against a magnet held for a while.
  double window_s = 3.0;
  /// Probability per log of a change point found where there is none (the χ²₃ test of a split
  /// against its standard errors, Bonferroni over the windows); default 1e-3.
  double false_alarm_probability = 1e-3;
  /// Smallest hard-iron step kept, as a fraction of the field magnitude; default 0.02 (the
  /// norm fit's Cauchy scale, MagFitParams::norm_loss_scale): a smaller step moves the norm by
  /// less than the robust loss already tolerates, so one hard iron serves. Windows whose
  /// gyro-aided standard error exceeds it take no part in the detection.
  double min_step_rel = 0.02;
  /// Segments shorter than this (s) are not fitted but left to the transient; default 10: a
  /// segment needs turns about several axes to determine its own hard iron.
  double min_segment_s = 10.0;
  /// auto keeps the segments only when they lower the norm spread (std/mean of |m| over the
  /// segments' samples) to at most this fraction of one hard iron's (the single fit's, or when
  /// that is refused the pooled gyro-aided estimate of the whole log); default 0.8: a real
  /// hard-iron step leaves a large spread to one hard iron, a spurious split barely changes it.
  double max_spread_ratio = 0.8;
  /// Where a segment's norm fit is refused, the known-field sphere fit and then the gyro-aided
  /// estimate are used only when their largest standard error (the gyro-aided one scaled like the
  /// windows') is below this fraction of the field magnitude; default 0.01 (0.5 µT on 50 µT):
  /// otherwise the segment is refused.
  double max_gyro_aided_std_rel = 0.01;
  template <class V>
  void Visit(V& v) {
    v("lag_s", &lag_s, io::Positive());
    v("window_s", &window_s, io::Positive());
    v("false_alarm_probability", &false_alarm_probability, io::OpenClosed(0.0, 1.0));
    v("min_step_rel", &min_step_rel, io::AtLeast(0.0));
    v("min_segment_s", &min_segment_s, io::AtLeast(0.0));
    v("max_spread_ratio", &max_spread_ratio, io::OpenClosed(0.0, 1.0));
    v("max_gyro_aided_std_rel", &max_gyro_aided_std_rel, io::Positive());
  }
};

/// The gyro-aided linear estimate of c = R_imu_mag · A · b over a set of samples (see above).
struct GyroAidedHardIron {
  bool ok = false;        ///< false: fewer than 10 differences or a singular normal matrix
  Vec3 c = Vec3::Zero();  ///< offset of u = R_imu_mag·A·m, IMU frame, mag unit
  Mat3 information = Mat3::Zero();  ///< inverse covariance of c (white residuals)
  double conditioning = 0.0;        ///< smallest / largest eigenvalue of the normal matrix
  double rms_residual = 0.0;        ///< per component
  int differences = 0;
};

/// One fitted segment and its diagnostics.
struct HardIronSegmentFit {
  double t_start_s = 0.0;
  double t_end_s = 0.0;
  int first = 0, last = 0;            ///< sample indices, inclusive
  Vec3 hard_iron = Vec3::Zero();      ///< b, mag frame and unit
  Vec3 hard_iron_std = Vec3::Zero();  ///< its standard error per axis
  std::string method;                 ///< "norm fit" or "gyro-aided"
  std::string norm_fit_refusal;       ///< why the norm fit was not used (empty when it was)
  double coverage = 0.0;              ///< of the calibrated directions
  double norm_spread_before = 0.0;    ///< std/mean of |m_raw| over the segment
  double norm_spread_after = 0.0;     ///< ... of |A (m − b)| with the segment's b
};

/// The segmentation's result and evidence.
struct HardIronSegmentation {
  /// true: segments are to be used (the evidence holds); false: one hard iron (`why` says why).
  bool used = false;
  std::string why;
  int windows = 0;                     ///< windows with a gyro-aided estimate
  double noise_scale = 1.0;            ///< factor on the windows' standard errors (≥ 1)
  double threshold = 0.0;              ///< χ²₃ threshold of a split
  std::vector<double> change_times_s;  ///< refined change points (also when not used)
  std::vector<HardIronSegmentFit> segments;
  /// Transients between segments, [t_start_s, t_end_s] pairs (the top-level hard iron applies).
  std::vector<std::pair<double, double>> transients;
  double norm_spread_single = 0.0;     ///< std/mean of |m| with one hard iron, segments' samples
  double norm_spread_segmented = 0.0;  ///< ... with each segment's own hard iron
  /// The fit whose soft iron, R_imu_mag and field are shared (see shared_source), with the
  /// top-level hard iron.
  MagFit shared;
  /// The segment whose hard iron is the top-level one (that holding for the longest time over
  /// the segments, e.g. the sensor without the magnet).
  int shared_segment = -1;
  /// Where the shared soft iron and rotation come from: a segment's fit, "the single fit",
  /// "identity" or "the gyro-aided frame" (whichever leaves the smaller norm spread).
  std::string shared_source;
};

/// The gyro-aided estimate over samples [first, last] of `u` (N x 3, IMU frame) with the
/// calibrated gyro `gyr` (rad/s) and times `t`; `lag` in samples.
GyroAidedHardIron EstimateGyroAidedHardIron(const VecX& t, const MatX3& gyr, const MatX3& u,
                                            int first, int last, int lag);

/// Finds the change points of the hard iron in `raw` (gyro corrected by `gyr_bias`, `gyr_scale`)
/// and, when there are some, fits each segment: the magnetometer fit `type` per segment, the
/// best-determined (richest type, then most readings) shared; each segment's hard iron then by the
/// identity norm fit with that soft iron, or by the gyro-aided estimate where the norm fit is
/// refused. `single` is the fit of the whole log (nullptr when it was refused: the detection then
/// uses A = I, R = I). Throws mimu::Error naming the segment when a segment is determined by
/// neither. Never throws for a log without change points (used = false).
HardIronSegmentation FitHardIronSegments(const ImuLog& raw, const Vec3& gyr_bias,
                                         const Mat3& gyr_scale, const MagFit* single,
                                         MagFitType type, const MagFitParams& mag_params,
                                         const HardIronSegmentParams& params = {});

/// Survival function of the χ² distribution with 3 degrees of freedom,
/// P(X > x) = erfc(√(x/2)) + √(2x/π) e^{−x/2}; and its inverse by bisection.
double ChiSquare3Survival(double x);
double ChiSquare3Quantile(double survival);

}  // namespace mimu::calib

#endif  // MIMU_CALIB_HARD_IRON_SEGMENTS_H_
