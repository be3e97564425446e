// Internal to smoother/: the stages of Smooth(), each a function on an explicit context, run in
// this order (smoother.cc):
//   PrepareMagnetometer   joint hard-iron start (sphere fit) and the magnetometer's latency,
//                         compensated in the log the problem sees
//   Discretise            knots, bias segments, knot times
//   Initialise            orientation and bias from an online filter pass
//   DetectRest            rest intervals, eroded at motion onsets
//   PreintegrateAll       gyro/accelerometer/magnetometer preintegration between knots
//   InitMagnetometer      reference field, heading-test mask, first (magnitude) disturbance
//                         mask, the soft-iron decision
//   then outer_iterations times:
//     BuildProblem        the Ceres problem on the current state (problem.cc)
//     SolveProblem        one Ceres solve (problem.cc), the covariance after the last
//     DetectDisturbances  (all but the last) reference re-read, disturbance mask, segment
//                         hard irons, the coverage switch of the joint hard iron
//   MakeResult            per-sample trajectory and summary
// Each stage reads and writes only the context fields its comment names.
#ifndef MIMU_SMOOTHER_STAGES_H_
#define MIMU_SMOOTHER_STAGES_H_

#include <ceres/ceres.h>

#include <memory>
#include <vector>

#include "core/types.h"
#include "smoother/mag_delay.h"
#include "smoother/preintegration.h"
#include "smoother/smoother.h"
#include "smoother/state.h"

namespace mimu::smoother::internal {

/// What the stages share. Filled stage by stage; the Ceres problem points into `st`, so a
/// Context is neither copied nor moved once a problem is built.
struct Context {
  explicit Context(const SmootherParams& params) : p(params) {}
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  const SmootherParams& p;

  // PrepareMagnetometer
  const ImuLog* log = nullptr;  ///< the log the problem sees (the input, or `shifted`)
  ImuLog shifted;               ///< the input with the magnetometer read at the gyro's time
  MagDelayEstimate delay;
  Vec3 hard_iron_start = Vec3::Zero();  ///< the joint hard iron's start (sphere fit or zero)
  bool hard_iron_auto = false;          ///< switched on by the auto_sphere policy
  bool use_mag = false;                 ///< the magnetometer enters the problem

  // Discretise
  int n = 0;                       ///< samples
  double dt = 0.0;                 ///< mean sample interval, s
  int interval = 0;                ///< knot interval, samples
  std::vector<int> knots;          ///< knot sample indices (nk)
  int nk = 0, ni = 0;              ///< knots, knot intervals (nk − 1)
  int nseg = 0;                    ///< gyro-bias segments
  std::vector<int> knot_bias_seg;  ///< bias segment of each knot interval (ni)
  std::vector<double> knot_t;      ///< time of each knot interval's first knot (ni)

  // Initialise
  State st;
  Vec3 bias_prior_mean = Vec3::Zero();

  // DetectRest
  std::vector<bool> rest;  ///< per sample

  // PreintegrateAll
  std::vector<KnotInterval> iv;  ///< ni

  // InitMagnetometer, DetectDisturbances
  double F_ref = 0.0, dip_ref = 0.0;  ///< reference magnitude (mag units) and dip (rad)
  std::vector<int> ref_idx;           ///< knot intervals that read the reference field
  /// The reference is the start window's (else the dominant field's, ReferenceSource::kAuto).
  bool reference_from_start = true;
  /// Distinct orientations (10° bins of the sensor-frame field) that see the start window's
  /// field and the dominant field (0 unless ReferenceSource::kAuto ran).
  int reference_start_directions = 0, reference_dominant_directions = 0;
  std::vector<bool> heading_checked;  ///< knots whose heading is tested (ni)
  std::vector<bool> mag_bad;          ///< disturbed knots (ni)
  std::vector<double> mag_score;      ///< detector score per knot (1 = at threshold)
  bool hard_iron_on = false;          ///< the joint hard iron is estimated
  bool soft_iron_on = false;          ///< the joint soft iron is estimated
  double mag_coverage = 0.0;          ///< coverage behind the last switch decision
  /// Magnetometer error std per sample, mag units: noise_rel times the first reference
  /// magnitude (kept for every solve).
  double mag_sigma = 0.0;

  // BuildProblem, SolveProblem
  ceres::EigenQuaternionManifold quat_manifold;  ///< shared by the knots' quaternion blocks
  ceres::Solver::Summary last;                   ///< of the latest solve
  double initial_cost = 0.0;                     ///< of the first solve
  int iterations = 0;                            ///< summed over solves
  double solve_time_s = 0.0;
  std::vector<Mat3> knot_cov;  ///< per knot, when compute_covariance

  /// Bias segment of sample s.
  int SegmentOf(int s) const;
};

/// Sets log, shifted, delay, hard_iron_start, hard_iron_auto, use_mag.
void PrepareMagnetometer(const ImuLog& log_in, Context* c);
/// Knot sample indices: every `interval` samples, and always the last sample (no tiny last gap).
std::vector<int> KnotIndices(int n, int interval);
/// Sets n, dt, interval, knots, nk, ni, nseg, knot_bias_seg, knot_t.
void Discretise(Context* c);
/// Sets st (orientation at knots, bias per segment, hard-iron start, sizes) and
/// bias_prior_mean from an init_filter pass over the log.
void Initialise(Context* c);
/// Rest flags per sample (all false when rest is disabled).
std::vector<bool> DetectRest(const ImuLog& log, const RestParams& p);
/// Sets iv at the current bias estimate.
void PreintegrateAll(Context* c);
/// Sets F_ref, dip_ref, ref_idx, reference_*, heading_checked, mag_bad, mag_score, st.field,
/// hard_iron_on, soft_iron_on, mag_coverage, mag_sigma. Throws mimu::Error when the magnetometer
/// reads zero.
void InitMagnetometer(Context* c);
/// Coverage (calib::DirectionCoverage) of the sensor-frame field directions of the knots that
/// are clean and not at rest; *count (if given) is how many.
double CleanMovingCoverage(const Context& c, int* count = nullptr);
/// Adds every parameter block and residual of solve `it` on the current state (problem.cc).
void BuildProblem(Context* c, ceres::Problem* problem);
/// Deletes a problem made by NewProblem, then its cost and loss functions: each cost function
/// once per residual block (BuildProblem makes one per residual), each loss once (they are
/// shared).
struct ProblemDeleter {
  void operator()(ceres::Problem* problem) const;
};
using OwnedProblem = std::unique_ptr<ceres::Problem, ProblemDeleter>;
/// An empty problem that owns none of its cost functions, losses or manifolds: Ceres' own
/// ownership keeps a pointer-keyed map of every cost function, whose upkeep grew faster than the
/// log (docs/tuning.md); the deleter frees them instead.
OwnedProblem NewProblem();
/// Solves solve `it` of outer_iterations; updates last, initial_cost, iterations,
/// solve_time_s, and knot_cov after the last solve when asked (problem.cc).
void SolveProblem(int it, Context* c, ceres::Problem* problem);
/// After solve `it` (not the last): hard_iron_on (auto_coverage, first solve), F_ref, dip_ref,
/// st.field (when not estimated), mag_bad, mag_score, segment hard irons.
void DetectDisturbances(int it, Context* c);
/// The per-sample trajectory and the summary (all but total_time_s); moves knot_cov out.
/// Throws mimu::Error when the last solve is not usable.
SmootherResult MakeResult(Context* c);

}  // namespace mimu::smoother::internal

#endif  // MIMU_SMOOTHER_STAGES_H_
