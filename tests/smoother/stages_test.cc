// The stages of Smooth() (smoother/stages.h), each on its own, on exact logs
// (tests/smoother/exact_log.h) and hand cases.
#include "smoother/stages.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "core/conventions.h"
#include "core/error.h"
#include "smoother/self_calibration.h"
#include "tests/core/expect_error.h"
#include "tests/smoother/exact_log.h"

namespace mimu::smoother {
namespace {

using mimu::testing::ExpectErrorContains;
using testing::ExactLog;
using testing::kDipRad;
using testing::kFieldUt;
using testing::MakeExactLog;

/// Rest for the first 3 s, a turn about a tilted axis for 3 s, rest again for 3 s.
ExactLog RestTurnRest() {
  return MakeExactLog(9.0, QuatFromEulerZyx(0.2, -0.1, 0.5), Vec3::Zero(), [](double t) -> Vec3 {
    return t > 3.0 && t <= 6.0 ? Vec3(0.6, -0.4, 1.2) : Vec3::Zero();
  });
}

/// A sensor tumbling about all three axes, so its field directions cover the sphere.
ExactLog Tumbling(double duration_s, const Vec3& hard_iron = Vec3::Zero()) {
  return MakeExactLog(
      duration_s, Quat::Identity(), Vec3::Zero(),
      [](double t) -> Vec3 {
        return Vec3(1.5 * std::sin(0.7 * t), 1.2 * std::cos(0.5 * t), 0.9 * std::sin(0.3 * t + 1));
      },
      hard_iron);
}

/// The context after the stages before InitMagnetometer.
void PrepareUpToPreintegration(const ImuLog& log, internal::Context* c) {
  internal::PrepareMagnetometer(log, c);
  internal::Discretise(c);
  internal::Initialise(c);
  c->rest = internal::DetectRest(*c->log, c->p.rest);
  internal::PreintegrateAll(c);
}

/// Problem options as Smooth() sets them: the context owns the quaternion manifold.
ceres::Problem::Options ProblemOptions() {
  ceres::Problem::Options o;
  o.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  return o;
}

/// The context after InitMagnetometer, and the first solve's problem built on it.
void BuildFirstProblem(const ImuLog& log, internal::Context* c, ceres::Problem* problem) {
  PrepareUpToPreintegration(log, c);
  internal::InitMagnetometer(c);
  internal::BuildProblem(c, problem);
}

TEST(SmootherStagesTest, KnotIndicesKeepTheLastSampleWithoutATinyGap) {
  // 23 samples every 5: the last gap (20 → 22) is 2 ≥ 5/2, so 22 is added.
  EXPECT_EQ(internal::KnotIndices(23, 5), (std::vector<int>{0, 5, 10, 15, 20, 22}));
  // 22 samples: 20 → 21 would be a gap of 1 < 2, so the last knot moves to 21.
  EXPECT_EQ(internal::KnotIndices(22, 5), (std::vector<int>{0, 5, 10, 15, 21}));
  EXPECT_EQ(internal::KnotIndices(3, 1), (std::vector<int>{0, 1, 2}));
}

TEST(SmootherStagesTest, DiscretiseSetsKnotsSegmentsAndTimes) {
  const ExactLog e = RestTurnRest();  // 901 samples at 100 Hz
  SmootherParams p;
  p.knot_rate_hz = 25.0;
  p.bias_segment_s = 2.0;
  internal::Context c(p);
  internal::PrepareMagnetometer(e.log, &c);
  internal::Discretise(&c);
  EXPECT_EQ(c.n, 901);
  EXPECT_EQ(c.interval, 4);  // round(100 / 25)
  EXPECT_EQ(c.nk, 226);      // 0, 4, ..., 900
  EXPECT_EQ(c.ni, 225);
  EXPECT_EQ(c.nseg, 5);  // floor(9 / 2) + 1
  for (int i = 0; i < c.ni; ++i) {
    EXPECT_NEAR(c.knot_t[i], 0.04 * i, 1e-12) << i;
    const double seg = 0.04 * i / 2.0;                     // knot time over the segment length
    if (std::abs(seg - std::round(seg)) < 1e-6) continue;  // on a boundary: either side
    EXPECT_EQ(c.knot_bias_seg[i], std::min(4, static_cast<int>(std::floor(seg)))) << i;
  }
}

TEST(SmootherStagesTest, DetectRestErodesMotionOnsetsButNotTheLogEnds) {
  const ExactLog e = RestTurnRest();
  RestParams p;
  p.margin_s = 0.25;
  const std::vector<bool> rest = internal::DetectRest(e.log, p);
  ASSERT_EQ(rest.size(), 901u);
  EXPECT_TRUE(rest[0]);     // the log's start is not a motion onset
  EXPECT_TRUE(rest[900]);   // nor its end
  EXPECT_TRUE(rest[200]);   // 2 s: still at rest
  EXPECT_FALSE(rest[290]);  // within 0.25 s (plus the detector's window) of the turn
  EXPECT_FALSE(rest[450]);  // turning
  EXPECT_FALSE(rest[610]);  // just after the turn
  EXPECT_TRUE(rest[750]);
  p.enabled = false;
  for (bool r : internal::DetectRest(e.log, p)) EXPECT_FALSE(r);
}

TEST(SmootherStagesTest, PrepareMagnetometerAppliesAFixedLatencyAndSkipsAnAbsentOne) {
  const ExactLog e = Tumbling(20.0);
  SmootherParams p;
  p.magnetometer.delay.fixed_s = 0.02;  // two samples
  internal::Context c(p);
  internal::PrepareMagnetometer(e.log, &c);
  EXPECT_TRUE(c.use_mag);
  EXPECT_FALSE(c.delay.estimated);
  EXPECT_EQ(c.delay.delay_s, 0.02);
  ASSERT_EQ(c.log, &c.shifted);
  // Read 20 ms later: sample k holds the input's sample k + 2.
  EXPECT_LT((c.log->mag.row(100) - e.log.mag.row(102)).norm(), 1e-9);
  // Magnetometer off: not used, nothing shifted, the input itself goes on.
  SmootherParams off;
  off.magnetometer.mode = MagMode::kOff;
  internal::Context c_off(off);
  internal::PrepareMagnetometer(e.log, &c_off);
  EXPECT_FALSE(c_off.use_mag);
  EXPECT_EQ(c_off.log, &e.log);
}

TEST(SmootherStagesTest, PrepareMagnetometerStartsTheHardIronAtTheSphereCentre) {
  const Vec3 b(12.0, -7.0, 20.0);  // µT, 0.5 |F|
  const ExactLog e = Tumbling(60.0, b);
  SmootherParams p;
  p.magnetometer.delay.fixed_s = 0.0;
  internal::Context off(p);
  internal::PrepareMagnetometer(e.log, &off);
  EXPECT_TRUE(off.hard_iron_start.isZero());  // policy off: no sphere fit at all
  p.magnetometer.hard_iron.policy = HardIronPolicy::kEstimate;
  internal::Context forced(p);
  internal::PrepareMagnetometer(e.log, &forced);
  EXPECT_LT((forced.hard_iron_start - b).norm(), 1e-3 * kFieldUt);
  EXPECT_FALSE(forced.hard_iron_auto);
  p.magnetometer.hard_iron.policy = HardIronPolicy::kAutoSphere;
  internal::Context automatic(p);
  internal::PrepareMagnetometer(e.log, &automatic);
  EXPECT_TRUE(automatic.hard_iron_auto);  // 0.5 |F| off-centre > auto_rel = 0.05
  EXPECT_LT((automatic.hard_iron_start - b).norm(), 1e-3 * kFieldUt);
}

TEST(SmootherStagesTest, InitialiseStartsAtTheFilterAndSizesTheState) {
  const ExactLog e = RestTurnRest();
  SmootherParams p;
  internal::Context c(p);
  internal::PrepareMagnetometer(e.log, &c);
  internal::Discretise(&c);
  internal::Initialise(&c);
  EXPECT_EQ(c.st.q.size(), 4u * c.nk);
  EXPECT_EQ(c.st.v.size(), 3u * c.nk);
  EXPECT_EQ(c.st.b.size(), 3u * c.nseg);
  EXPECT_EQ(c.st.knot_seg, std::vector<int>(c.ni, -1));
  // Exact readings: the initialisation filter is within a few degrees of the truth.
  for (int i = 0; i < c.nk; i += 25) {
    EXPECT_LT(AngleBetween(c.st.Q(i), e.q[c.knots[i]]) * kRadToDeg, 3.0) << i;
  }
  EXPECT_EQ(c.bias_prior_mean, c.st.B(0));
}

TEST(SmootherStagesTest, InitMagnetometerReadsTheReferenceOrTakesTheGivenOne) {
  const ExactLog e = RestTurnRest();
  SmootherParams p;
  p.magnetometer.delay.fixed_s = 0.0;
  internal::Context c(p);
  PrepareUpToPreintegration(e.log, &c);
  internal::InitMagnetometer(&c);
  EXPECT_NEAR(c.F_ref, kFieldUt, 1e-9);              // the window's median magnitude
  EXPECT_NEAR(c.dip_ref, kDipRad, 3.0 * kDegToRad);  // through the filter's tilt
  EXPECT_DOUBLE_EQ(c.mag_sigma, p.magnetometer.noise_rel * c.F_ref);
  EXPECT_EQ(c.st.field[0], c.F_ref);
  for (bool bad : c.mag_bad) EXPECT_FALSE(bad);  // exact field: nothing disturbed
  // A given dip of 0 is used as 0, not read as "estimate it".
  SmootherParams given = p;
  given.magnetometer.reference.dip_deg = 0.0;
  given.magnetometer.reference.field_magnitude = 45.0;
  internal::Context cg(given);
  PrepareUpToPreintegration(e.log, &cg);
  internal::InitMagnetometer(&cg);
  EXPECT_EQ(cg.dip_ref, 0.0);
  EXPECT_EQ(cg.F_ref, 45.0);
}

TEST(SmootherStagesTest, InitMagnetometerRefusesAZeroField) {
  // Zero during the reference window only (an all-zero magnetometer is refused earlier, by the
  // initialisation filter).
  ExactLog e = RestTurnRest();
  for (int k = 0; k < e.log.size(); ++k)
    if (e.log.t[k] <= 2.5) e.log.mag.row(k).setZero();
  SmootherParams p;
  p.magnetometer.delay.fixed_s = 0.0;
  p.magnetometer.reference.window_s = 2.0;
  internal::Context c(p);
  PrepareUpToPreintegration(e.log, &c);
  ExpectErrorContains([&] { internal::InitMagnetometer(&c); }, {"magnetometer reads zero"});
}

TEST(SmootherStagesTest, BuildProblemAddsOneFactorSetPerKnotInterval) {
  const ExactLog e = RestTurnRest();
  SmootherParams p;
  p.magnetometer.delay.fixed_s = 0.0;
  internal::Context c(p);
  ceres::Problem problem(ProblemOptions());
  BuildFirstProblem(e.log, &c, &problem);
  int rest_intervals = 0;
  for (int i = 0; i < c.ni; ++i) {
    bool all = true;
    for (int s = c.knots[i]; s <= c.knots[i + 1]; ++s) all = all && c.rest[s];
    rest_intervals += all;
  }
  ASSERT_GT(rest_intervals, 0);
  // Per interval: gyro, velocity, velocity prior, heading (no knot disturbed); per rest
  // interval a rest factor; bias prior and random walks.
  EXPECT_EQ(problem.NumResidualBlocks(), 4 * c.ni + rest_intervals + 1 + (c.nseg - 1));
  // Blocks: q and v per knot, bias per segment, accelerometer bias, hard iron, soft iron, field.
  EXPECT_EQ(problem.NumParameterBlocks(), 2 * c.nk + c.nseg + 4);
  // 6-axis: no magnetometer residuals, and the heading gauge instead.
  SmootherParams six = p;
  six.magnetometer.mode = MagMode::kOff;
  internal::Context c6(six);
  ceres::Problem problem6(ProblemOptions());
  BuildFirstProblem(e.log, &c6, &problem6);
  EXPECT_EQ(problem6.NumResidualBlocks(), 3 * c6.ni + rest_intervals + 1 + (c6.nseg - 1) + 1);
}

TEST(SmootherStagesTest, SolveAndDetectFlagAFieldChangeAndKeepTheRest) {
  // A tumbling log whose field grows by 30 % over 12–16 s (a magnet nearby): after one solve
  // the detector flags those knots (plus its margins) and no knot far from them.
  ExactLog e = Tumbling(30.0);
  for (int k = 0; k < e.log.size(); ++k) {
    if (e.log.t[k] >= 12.0 && e.log.t[k] < 16.0) e.log.mag.row(k) *= 1.3;
  }
  SmootherParams p;
  p.magnetometer.delay.fixed_s = 0.0;
  internal::Context c(p);
  ceres::Problem problem(ProblemOptions());
  BuildFirstProblem(e.log, &c, &problem);
  internal::SolveProblem(0, &c, &problem);
  ASSERT_TRUE(c.last.IsSolutionUsable());
  EXPECT_GT(c.iterations, 0);
  internal::DetectDisturbances(0, &c);
  for (int i = 0; i < c.ni; ++i) {
    const double t = c.knot_t[i];
    if (t >= 12.1 && t < 15.9) {
      EXPECT_TRUE(c.mag_bad[i]) << t;
    }
    if (t < 10.0 || t > 18.0) {
      EXPECT_FALSE(c.mag_bad[i]) << t;
    }
  }
}

TEST(SmootherStagesTest, AutoCoverageSwitchesTheHardIronOnAfterTheFirstSolve) {
  // The tumbling log covers the sphere of field directions (coverage near 1/3): the
  // auto_coverage policy switches the joint hard iron on after the first solve when the
  // coverage reaches min_coverage, and leaves it off when it does not.
  const ExactLog e = Tumbling(30.0);
  for (const double min_coverage : {0.01, 0.9}) {
    SmootherParams p;
    p.magnetometer.delay.fixed_s = 0.0;
    p.magnetometer.hard_iron.policy = HardIronPolicy::kAutoCoverage;
    p.magnetometer.hard_iron.min_coverage = min_coverage;
    internal::Context c(p);
    ceres::Problem problem(ProblemOptions());
    BuildFirstProblem(e.log, &c, &problem);
    EXPECT_FALSE(c.hard_iron_on);  // decided after the first solve, not before
    internal::SolveProblem(0, &c, &problem);
    ASSERT_TRUE(c.last.IsSolutionUsable());
    internal::DetectDisturbances(0, &c);
    EXPECT_GT(c.mag_coverage, 0.1);
    EXPECT_LT(c.mag_coverage, 1.0 / 3.0 + 1e-9);
    EXPECT_EQ(c.hard_iron_on, min_coverage < c.mag_coverage) << min_coverage;
  }
}

/// Tumbling for 120 s (twelve 10 s blocks of the held-out test) with a hard iron of `b_rel`
/// field magnitudes along a fixed direction and white noise of `noise_rel` field magnitudes per
/// axis on the magnetometer.
ImuLog NoisyTumbling(double b_rel, double noise_rel) {
  const Vec3 b = b_rel * kFieldUt * Vec3(0.6, -0.48, 0.64);  // |(0.6, −0.48, 0.64)| = 1
  ExactLog e = Tumbling(120.0, b);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, noise_rel * kFieldUt);
  for (int k = 0; k < e.log.size(); ++k) {
    for (int a = 0; a < 3; ++a) e.log.mag(k, a) += noise(rng);
  }
  return e.log;
}

TEST(SelfCalibrationTest, TheNoiseFloorIsTheMagnetometersNoiseAndExplainsACalibratedLog) {
  // A calibrated magnetometer with 0.4 % noise per axis: its magnitude noise is 0.4 % too (the
  // radial component), whose median |deviation| is 0.674 × 0.4 % (Gaussian). The held-out
  // spread is that noise and nothing else, so there is nothing to calibrate.
  constexpr double kNoise = 0.004;
  const double expected = 0.6745 * kNoise;
  SelfCalibrationReport r;
  EXPECT_FALSE(LooksUncalibrated(NoisyTumbling(0.0, kNoise), SelfCalibrationParams(), &r));
  EXPECT_NEAR(r.noise_spread, expected, 0.1 * expected);
  EXPECT_NEAR(r.spread_before, expected, 0.1 * expected);
  EXPECT_EQ(r.decision, "not needed");
  EXPECT_NE(r.reason.find("noise"), std::string::npos) << r.reason;
}

TEST(SelfCalibrationTest, ACalibrationErrorAsSmallAsTheNoiseIsFoundBeyondTheNoise) {
  // A hard iron of 0.8 % F (magnitude deviation b·u, uniform in ±0.8 %: median 0.4 %) under
  // 0.4 % noise: the ellipsoid removes the hard iron's part of the spread but not the noise, so
  // after over before stays above max_spread_ratio, while beyond the noise (raw simulated A
  // seed 5's case, self_calibration.h) nearly all of the spread is explained.
  constexpr double kNoise = 0.004;
  const SelfCalibrationParams p;
  SelfCalibrationReport r;
  EXPECT_TRUE(LooksUncalibrated(NoisyTumbling(0.008, kNoise), p, &r));
  EXPECT_GT(r.spread_after, p.max_spread_ratio * r.spread_before);  // the premise
  EXPECT_NEAR(r.noise_spread, 0.6745 * kNoise, 0.1 * 0.6745 * kNoise);
  // Without noise, the same hard iron: found by the plain ratio too, and a zero noise floor.
  SelfCalibrationReport clean;
  EXPECT_TRUE(LooksUncalibrated(NoisyTumbling(0.008, 0.0), p, &clean));
  EXPECT_LT(clean.noise_spread, 1e-3 * clean.spread_before);
  EXPECT_LT(clean.spread_after, p.max_spread_ratio * clean.spread_before);
}

}  // namespace
}  // namespace mimu::smoother
