// The smoother on the simulated standardized tests of Fan, Li, Liu 2018 (Sensors 18:76,
// Section 3; sim/scenarios.h), each log calibrated with the simulator's true calibration (the
// paper feeds calibrated data to every method, Figure 1), smoothed with default parameters and
// scored against the simulated truth. Bounds and where they come from:
//   - "Good" in Table 5: RMSE ≤ 2° in roll, pitch and yaw, in every test (the paper's four
//     filters are "Poor" in D and E); yaw RMSE in E60 ≤ 1° (issue 5).
//   - B: roll and pitch move < 0.05° while the magnet approaches (issue 5; the paper's IECF and
//     DLKF are "nearly unchanged", GDA moves 3.08°), with the heading-only magnetometer.
//   - C: the gyro bias error is below the simulator's 1σ bias random-walk excursion over the
//     20 min (sim/sensors.h); yaw stays within IECF's 0.186° of Section 4.3.
//   - 6-axis A: inclination ≤ 0.5°; heading correct up to one constant offset.
//   - disturbance flags cover the simulated disturbed samples (truth mag_disturbed: field
//     perturbation > 1 % of F) and nothing beyond the detector's margin.
// Measured on this machine when written: roll/pitch/yaw RMSE ≤ 0.17° in every
// scenario, E60 yaw 0.13° (seed 1) and 0.03° (seed 2), B roll/pitch deviation 0.006°/0.004°,
// C bias error 2.3e-5 rad/s, C yaw deviation 0.008°, 6-axis A inclination 0.07°.
//
// Each (scenario, seed, parameters) is simulated and smoothed once per process (ctest runs
// every test in its own process; C costs ≈ 5 s there).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "core/conventions.h"
#include "core/params_json.h"
#include "eval/metrics.h"
#include "sim/scenario_json.h"
#include "sim/scenarios.h"
#include "smoother/smoother.h"

namespace mimu::smoother {
namespace {

/// Table 5 of Fan et al. 2018: "Good" is ≤ 2° RMSE.
constexpr double kGoodDeg = 2.0;
/// Issue 5, Done when: yaw RMSE in E60.
constexpr double kE60YawDeg = 1.0;
/// Issue 5, Done when: roll/pitch change in B.
constexpr double kBAttitudeDeg = 0.05;
/// Fan et al. 2018, Section 4.3: IECF with rejection kept yaw within 0.186° over test C.
constexpr double kCYawPaperDeg = 0.186;
/// 6-axis inclination bound on A (a clean-field rotation test with static holds).
constexpr double kSixAxisInclinationDeg = 0.5;
/// sim/sensors.h GyroParams: bias random walk 1e-4 °/s/√s; its 1σ per-axis excursion over the
/// 20 min of C is 1e-4 · √1200 °/s = 6.0e-5 rad/s. The smoothed bias must be closer to the
/// truth than that. (Expected floor: the gyro's 0.01 °/s/√Hz white noise averaged over the
/// smoother's ~50 s bias window, noise.gyr_noise_density / gyroscope.bias_random_walk: ≈
/// 2.5e-5 rad/s.)
const double kBiasErrorRadS = 1e-4 * std::sqrt(1200.0) * kDegToRad;

struct SimRun {
  sim::SimOutput sim;
  ImuLog calibrated;
  SmootherResult result;
};

/// Variants of the calibration applied before smoothing.
enum class GyroCalibration { kTrue, kWithoutBias };

/// Simulates `scenario`, calibrates it and smooths it; cached per process.
const SimRun& Smoothed(const std::string& scenario, uint64_t seed,
                       const nlohmann::json& params = nlohmann::json::object(),
                       double duration_s = -1.0, GyroCalibration gyro = GyroCalibration::kTrue) {
  static std::map<std::string, SimRun> cache;
  const std::string key = scenario + "/" + std::to_string(seed) + "/" + params.dump() + "/" +
                          std::to_string(duration_s) + "/" + std::to_string(static_cast<int>(gyro));
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  SimRun r;
  r.sim = sim::RunScenario(scenario, seed, nlohmann::json::object(), duration_s);
  Calibration cal = r.sim.true_calibration;
  if (gyro == GyroCalibration::kWithoutBias) cal.gyr_bias.setZero();
  r.calibrated = cal.Apply(r.sim.imu);
  r.result = Smooth(r.calibrated, io::ParamsFromJson<SmootherParams>(params, "test params"));
  return cache.emplace(key, std::move(r)).first->second;
}

double LastTime(const ImuLog& log) { return log.t[log.size() - 1]; }

/// The largest of the roll, pitch and yaw RMSEs of `r` against `truth`, deg (Table 5's headline).
double WorstRpyDeg(const SmootherResult& r, const Trajectory& truth) {
  return eval::ScoreOrientation(r.trajectory, truth).all.max_rpy_deg();
}

/// Issue 15's target for a raw log smoothed with the defaults (`r` of `s.imu`): the full fit
/// applied, Good, and within 0.2° of the log calibrated with the simulator's truth.
void ExpectFullSelfCalibrationWithinTarget(const sim::SimOutput& s, const SmootherResult& r) {
  const SelfCalibrationReport& sc = r.summary.self_calibration;
  EXPECT_EQ(sc.decision, "applied") << sc.reason;
  EXPECT_EQ(sc.fit_type, "full");
  const double worst = WorstRpyDeg(r, s.truth);
  EXPECT_LT(worst, kGoodDeg);
  EXPECT_LT(worst - WorstRpyDeg(Smooth(s.true_calibration.Apply(s.imu)), s.truth), 0.2);
}

/// Start of the first planned disturbance episode, s.
double FirstEventStart(const sim::SimOutput& s) {
  double t = 1e300;
  for (const auto& e : s.events) t = std::min(t, e.start_s);
  return t;
}

// --- Every scenario: Table 5 "Good", summary ---

using Case = std::tuple<std::string, uint64_t>;

class SmootherSimScenarioTest : public ::testing::TestWithParam<Case> {};

TEST_P(SmootherSimScenarioTest, GoodInRollPitchYawAndSummarySane) {
  const auto& [scenario, seed] = GetParam();
  const SimRun& r = Smoothed(scenario, seed);
  const eval::OrientationMetrics m = eval::ScoreOrientation(r.result.trajectory, r.sim.truth);
  EXPECT_EQ(m.all.samples, r.calibrated.size());
  EXPECT_LE(m.all.roll_deg, kGoodDeg);
  EXPECT_LE(m.all.pitch_deg, kGoodDeg);
  EXPECT_LE(m.all.yaw_deg, kGoodDeg);

  const SmootherSummary& s = r.result.summary;
  EXPECT_TRUE(s.usable) << s.brief_report;
  EXPECT_GT(s.iterations, 0);
  EXPECT_GT(s.num_knots, 1);
  EXPECT_GE(s.knot_interval, 1);
  // The reference field comes from the clean first 10 s. Calibrated readings are the true
  // field plus 0.2 µT white noise per sample (MTw density at 100 Hz): the median over ~1000
  // samples is within ~0.01 µT, so 1 % (0.5 µT) and 0.5° of dip are generous.
  const double F = r.sim.true_calibration.field_magnitude;
  ASSERT_GT(F, 0.0);
  EXPECT_NEAR(s.field_magnitude, F, 0.01 * F);
  EXPECT_NEAR(s.dip_deg, r.sim.true_calibration.dip_deg, 0.5);
  EXPECT_GE(s.mag_rejected_fraction, 0.0);
  EXPECT_LE(s.mag_rejected_fraction, 1.0);
}

INSTANTIATE_TEST_SUITE_P(Paper, SmootherSimScenarioTest,
                         ::testing::Values(Case{"A", 1}, Case{"B", 1}, Case{"C", 1}, Case{"D", 1},
                                           Case{"D", 2}, Case{"E10", 1}, Case{"E30", 1},
                                           Case{"E60", 1}, Case{"E60", 2}),
                         [](const auto& info) {
                           return std::get<0>(info.param) + "_seed" +
                                  std::to_string(std::get<1>(info.param));
                         });

class SmootherSimE60Test : public ::testing::TestWithParam<uint64_t> {};

TEST_P(SmootherSimE60Test, YawWithinOneDegree) {
  const SimRun& r = Smoothed("E60", GetParam());
  EXPECT_LE(eval::ScoreOrientation(r.result.trajectory, r.sim.truth).all.yaw_deg, kE60YawDeg);
}

INSTANTIATE_TEST_SUITE_P(Seeds, SmootherSimE60Test, ::testing::Values(1, 2),
                         [](const auto& info) { return "seed" + std::to_string(info.param); });

// --- B: attitude decoupled from the magnetometer ---

/// Largest roll/pitch deviation from the value just before the first approach, deg.
double AttitudeDeviationDeg(const SimRun& r) {
  const double t0 = FirstEventStart(r.sim) - 0.5;
  const eval::EulerDeviation dev =
      eval::MaxEulerDeviation(r.result.trajectory, t0, LastTime(r.calibrated));
  return std::max(dev.max_abs_deg[0], dev.max_abs_deg[1]);
}

TEST(SmootherSimTest, BRollPitchUnmovedByTheMagnet) {
  const SimRun& r = Smoothed("B", 1);
  ASSERT_EQ(r.sim.events.size(), 5u);
  EXPECT_LT(AttitudeDeviationDeg(r), kBAttitudeDeg);
}

TEST(SmootherSimTest, BHeadingOnlyModeDecouplesEvenWithoutRejection) {
  // Rejection off (thresholds out of reach), as in the paper's Test B (Section 3.2): the
  // heading-only factor can still not tilt the estimate, the full-vector factor can.
  const nlohmann::json no_rejection = {{"magnetometer",
                                        {{"disturbance",
                                          {{"norm_threshold_rel", 100.0},
                                           {"dip_threshold_deg", 180.0},
                                           {"heading_threshold_deg", 180.0}}}}}};
  nlohmann::json heading = no_rejection, full = no_rejection;
  heading["magnetometer"]["mode"] = "heading";
  full["magnetometer"]["mode"] = "full";
  const SimRun& rh = Smoothed("B", 1, heading);
  const SimRun& rf = Smoothed("B", 1, full);
  EXPECT_EQ(rh.result.summary.mag_rejected_fraction, 0.0);
  EXPECT_EQ(rf.result.summary.mag_rejected_fraction, 0.0);
  const double dev_heading = AttitudeDeviationDeg(rh), dev_full = AttitudeDeviationDeg(rf);
  EXPECT_LT(dev_heading, kBAttitudeDeg);
  // Measured: full 0.056°, heading-only 0.006°.
  EXPECT_GT(dev_full, 3.0 * dev_heading);
}

// --- A: 6-axis ---

TEST(SmootherSimTest, ASixAxisInclinationGoodHeadingUpToAConstant) {
  const SimRun& r = Smoothed("A", 1, {{"magnetometer", {{"mode", "off"}}}});
  eval::ScoreOptions remove;
  remove.remove_heading_offset = true;
  const eval::OrientationMetrics m =
      eval::ScoreOrientation(r.result.trajectory, r.sim.truth, remove);
  const eval::OrientationMetrics raw = eval::ScoreOrientation(r.result.trajectory, r.sim.truth);
  EXPECT_LE(m.all.inclination_deg, kSixAxisInclinationDeg);
  // Without a magnetometer the heading is fixed only up to the gauge (pinned at the first knot):
  // after removing one constant offset it is as good as the inclination...
  EXPECT_LE(m.all.heading_deg, kSixAxisInclinationDeg);
  // ...and before, the heading error is that constant: its RMSE equals |offset|.
  EXPECT_NEAR(raw.all.heading_deg, std::abs(m.heading_offset_deg), kSixAxisInclinationDeg);
  EXPECT_EQ(r.result.summary.field_magnitude, 0.0);
  EXPECT_EQ(r.result.trajectory.extra.Find("mag_disturbed")->sum(), 0.0);
}

// --- C: gyro bias and yaw over 20 min of strong disturbance ---

/// Mean norm of the smoothed bias' error against the residual bias of the calibrated gyro:
/// gyr_cal = K⁻¹ (raw − b_cal), raw = K ω + b_g + β, so the residual is ≈ b_g + β − b_cal
/// (truth.gyr_bias − calibration.gyr_bias; K⁻¹ ≈ I to 0.1 %).
double MeanBiasErrorRadS(const SimRun& r, const Vec3& calibration_bias) {
  const MatX3 residual = r.sim.truth.gyr_bias.rowwise() - calibration_bias.transpose();
  return (r.result.trajectory.gyr_bias - residual).rowwise().norm().mean();
}

TEST(SmootherSimTest, CGyroBiasTracksTruthAndYawHolds) {
  const SimRun& r = Smoothed("C", 1);
  ASSERT_GT(LastTime(r.calibrated), 19.0 * 60.0);
  ASSERT_TRUE(r.result.trajectory.has_bias());
  EXPECT_LT(MeanBiasErrorRadS(r, r.sim.true_calibration.gyr_bias), kBiasErrorRadS);
  const eval::EulerDeviation dev = eval::MaxEulerDeviation(
      r.result.trajectory, FirstEventStart(r.sim) - 1.0, LastTime(r.calibrated));
  EXPECT_LT(dev.max_abs_deg[2], kCYawPaperDeg);
}

TEST(SmootherSimTest, GyroBiasRecoveredWithoutGyroCalibration) {
  // The same static test (5 min of it) with the gyro bias left in the log: the residual is
  // then the sensor's constant bias b_g (0.25 °/s per axis drawn, sim/sensors.h), which the
  // smoother must find to the same accuracy. This is what makes the bound above meaningful:
  // with the true calibration the residual β alone is of the order of the bound.
  const SimRun& r =
      Smoothed("C", 1, nlohmann::json::object(), 300.0, GyroCalibration::kWithoutBias);
  const double bias_norm = r.sim.truth.gyr_bias.rowwise().norm().mean();
  ASSERT_GT(bias_norm, 20.0 * kBiasErrorRadS);
  EXPECT_LT(MeanBiasErrorRadS(r, Vec3::Zero()), kBiasErrorRadS);
  EXPECT_LE(eval::ScoreOrientation(r.result.trajectory, r.sim.truth).all.yaw_deg, kGoodDeg);
}

// --- Disturbance flags against the simulated truth ---

class SmootherSimFlagTest : public ::testing::TestWithParam<std::string> {};

TEST_P(SmootherSimFlagTest, FlagsCoverTheDisturbedSamplesAndNoMore) {
  const SimRun& r = Smoothed(GetParam(), 1);
  const VecX* truth = r.sim.truth.extra.Find("mag_disturbed");
  const VecX* flag = r.result.trajectory.extra.Find("mag_disturbed");
  ASSERT_NE(truth, nullptr);
  ASSERT_NE(flag, nullptr);
  const VecX& t = r.calibrated.t;
  const int n = r.calibrated.size();
  int disturbed = 0, caught = 0;
  double first = 1e300, last = -1e300;
  for (int k = 0; k < n; ++k) {
    if ((*truth)[k] < 0.5) continue;
    ++disturbed;
    caught += (*flag)[k] > 0.5;
    first = std::min(first, t[k]);
    last = std::max(last, t[k]);
  }
  ASSERT_GT(disturbed, 1000);
  EXPECT_GE(caught, 0.9 * disturbed) << caught << " of " << disturbed;
  // The clean start (the reference window) is not flagged: nothing before the first truly
  // disturbed sample minus the detector's margin (0.5 s) and one knot.
  const double reach = SmootherParams().magnetometer.disturbance.margin_s + 0.1;
  int early = 0, late = 0, far = 0;
  for (int k = 0; k < n; ++k) {
    if ((*flag)[k] < 0.5) continue;
    early += t[k] < first - reach;
    late += t[k] > last + reach;
    // Nothing flagged farther than the margin from a truly disturbed sample (a linear scan of
    // the truth around k is enough: episodes here are long).
    bool near = false;
    for (int j = k; j >= 0 && t[j] >= t[k] - reach && !near; --j) near = (*truth)[j] > 0.5;
    for (int j = k; j < n && t[j] <= t[k] + reach && !near; ++j) near = (*truth)[j] > 0.5;
    far += !near;
  }
  EXPECT_EQ(early, 0);
  EXPECT_EQ(late, 0);
  EXPECT_EQ(far, 0);
}

INSTANTIATE_TEST_SUITE_P(Scenarios, SmootherSimFlagTest, ::testing::Values("C", "E60"),
                         [](const auto& info) { return info.param; });

// --- Output layout and the time convention ---

TEST(SmootherSimTest, OutputOneUnitQuaternionPerSampleAfterGyroSampleK) {
  const SimRun& r = Smoothed("A", 1);
  const Trajectory& tr = r.result.trajectory;
  const int n = r.calibrated.size();
  ASSERT_EQ(tr.size(), n);
  EXPECT_EQ(tr.t, r.calibrated.t);
  ASSERT_EQ(tr.q_wxyz.rows(), n);
  EXPECT_LT((tr.q_wxyz.rowwise().norm().array() - 1.0).abs().maxCoeff(), 1e-9);
  ASSERT_EQ(tr.gyr_bias.rows(), n);
  EXPECT_TRUE(tr.gyr_bias.allFinite());
  for (const char* name : {"mag_disturbed", "acc_disturbed", "rest"}) {
    const VecX* c = tr.extra.Find(name);
    ASSERT_NE(c, nullptr) << name;
    ASSERT_EQ(c->size(), n) << name;
    EXPECT_TRUE((c->array() == 0.0 || c->array() == 1.0).all()) << name << " is not 0/1";
  }
  // The static holds of A are detected as rest (the truth's rest column: rate and acceleration
  // exactly zero), so the column is not trivially zero.
  EXPECT_GT(tr.extra.Find("rest")->sum(), 0.2 * n);
  EXPECT_NO_THROW(tr.Validate("smoothed A"));

  // q_k is the orientation after gyro sample k: against the truth at the same index the
  // error is far smaller than against the truth one sample earlier or later (A rotates at up
  // to ~120 °/s RMS: one sample is ~1° there; conventions.h: 0.3–0.8° on fast motion).
  auto dynamic_rmse_deg = [&](int shift) {
    double se = 0.0;
    int count = 0;
    for (int k = 1; k + 1 < n; ++k) {
      if (r.calibrated.gyr.row(k).norm() < 20.0 * kDegToRad) continue;  // paper's dynamic split
      const double e = AngleBetween(tr.q(k), r.sim.truth.q(k + shift));
      se += e * e;
      ++count;
    }
    return std::sqrt(se / count) * kRadToDeg;
  };
  const double aligned = dynamic_rmse_deg(0);
  EXPECT_LT(aligned, 0.5 * dynamic_rmse_deg(-1));
  EXPECT_LT(aligned, 0.5 * dynamic_rmse_deg(+1));
  // q_0 is the orientation at t_0 (before any gyro sample is applied): within the inclination
  // bound of the truth's first sample.
  EXPECT_LT(AngleBetween(tr.q(0), r.sim.truth.q(0)) * kRadToDeg, kSixAxisInclinationDeg);
}

/// Scenario A calibrated with the simulator's true calibration, the field magnitude F of its
/// initial rest, and the offset the hard-iron tests add: b = [0.3, −0.2, 0.25] F (0.44 F).
struct OffsetCase {
  sim::SimOutput sim;
  ImuLog log;
  double F = 0.0;
  Vec3 b = Vec3::Zero();
};
OffsetCase CalibratedA(uint64_t seed, double duration_s = -1.0) {
  OffsetCase c;
  c.sim = sim::RunScenario("A", seed, nlohmann::json::object(), duration_s);
  c.log = c.sim.true_calibration.Apply(c.sim.imu);
  for (int k = 0; k < 100; ++k) c.F += c.log.mag.row(k).norm() / 100.0;
  c.b = Vec3(0.3, -0.2, 0.25) * c.F;
  return c;
}

/// Joint hard iron: scenario A calibrated, then an offset of `hard_iron_rel`·F added to every
/// magnetometer sample (an uncalibrated magnetometer). Without the joint estimate the
/// magnitude test rejects most of the log and the heading drifts or follows the offset; with it
/// (started from the sphere fit, calib/mag_sphere.h) the offset is recovered and yaw is as good
/// as on the clean log. Measured when written (seeds 1, 2; offset 0.42 F): without 2.3°/48.8°
/// yaw RMSE, with 0.08°/0.08°, offset error < 0.001 F.
class SmootherSimHardIronTest : public ::testing::TestWithParam<uint64_t> {};

TEST_P(SmootherSimHardIronTest, JointHardIronRecoversAnUncalibratedOffset) {
  OffsetCase c = CalibratedA(GetParam());
  const sim::SimOutput& s = c.sim;
  ImuLog& log = c.log;
  const double F = c.F;
  const Vec3 b = c.b;
  log.mag.rowwise() += b.transpose();
  // The joint hard iron alone: the self-calibration that would remove the offset first is off.
  SmootherParams off_params;
  off_params.magnetometer.self_calibration.mode = SelfCalibrationMode::kOff;
  SmootherParams forced = off_params;
  forced.magnetometer.hard_iron.policy = HardIronPolicy::kEstimate;
  SmootherParams automatic = off_params;
  automatic.magnetometer.hard_iron.policy = HardIronPolicy::kAutoSphere;
  const SmootherResult on = Smooth(log, forced);
  const SmootherResult aut = Smooth(log, automatic);   // switched on by itself
  const SmootherResult off = Smooth(log, off_params);  // default hard-iron policy: off
  const double yaw_on = eval::ScoreOrientation(on.trajectory, s.truth).all.yaw_deg;
  const double yaw_auto = eval::ScoreOrientation(aut.trajectory, s.truth).all.yaw_deg;
  const double yaw_off = eval::ScoreOrientation(off.trajectory, s.truth).all.yaw_deg;
  EXPECT_TRUE(on.summary.hard_iron_estimated);
  EXPECT_FALSE(on.summary.hard_iron_auto);
  EXPECT_LT((on.summary.hard_iron - b).norm(), 0.01 * F);
  EXPECT_LT((on.summary.hard_iron_start - b).norm(), 0.01 * F);  // the sphere fit alone
  EXPECT_LT(yaw_on, 0.5);  // A on the clean log: ≤ 0.17° (header)
  EXPECT_LT(yaw_on, yaw_off);
  EXPECT_LT(on.summary.mag_rejected_fraction, 0.05);
  EXPECT_TRUE(aut.summary.hard_iron_estimated);
  EXPECT_TRUE(aut.summary.hard_iron_auto);
  EXPECT_LT((aut.summary.hard_iron - b).norm(), 0.01 * F);
  EXPECT_LT(yaw_auto, 0.5);
  EXPECT_FALSE(off.summary.hard_iron_estimated);
  // With the defaults the self-calibration finds and removes the offset before the smoothing.
  const SmootherResult def = Smooth(log);
  EXPECT_EQ(def.summary.self_calibration.decision, "applied");
  EXPECT_LT((def.summary.self_calibration.hard_iron - b).norm(), 0.01 * F);
  EXPECT_LT(eval::ScoreOrientation(def.trajectory, s.truth).all.yaw_deg, 0.5);
}

TEST(SmootherSimTest, MagnetAttachedForAWhileIsASegmentNotAnUncalibratedSensor) {
  // Scenario A, calibrated, with a magnet of 0.42 F attached over 30–60 s: the whole-log sphere
  // fit is a compromise between the clean and the attached sphere, which must not switch the
  // global hard iron on (measured when written, seed 1: it did, and yaw went to 41°). With
  // the segment hard iron (magnetometer.segments) the attached stretch is fitted and used again.
  OffsetCase c = CalibratedA(1);
  const sim::SimOutput& s = c.sim;
  ImuLog& log = c.log;
  const Vec3 b = c.b;
  auto attached = [&](int k) { return log.t[k] >= 30.0 && log.t[k] < 60.0; };
  for (int k = 0; k < log.size(); ++k)
    if (attached(k)) log.mag.row(k) += b.transpose();
  SmootherParams automatic;
  automatic.magnetometer.hard_iron.policy = HardIronPolicy::kAutoSphere;
  const SmootherResult plain = Smooth(log, automatic);
  EXPECT_FALSE(plain.summary.hard_iron_auto);
  EXPECT_FALSE(plain.summary.hard_iron_estimated);
  EXPECT_LT(eval::ScoreOrientation(plain.trajectory, s.truth).all.yaw_deg, 0.5);
  SmootherParams seg;
  seg.magnetometer.segments.enabled = true;
  const SmootherResult r = Smooth(log, seg);
  EXPECT_LT(eval::ScoreOrientation(r.trajectory, s.truth).all.yaw_deg, 0.5);
  const VecX& comp = *r.trajectory.extra.Find("mag_compensated");
  int in = 0, n_in = 0, out = 0;
  for (int k = 0; k < log.size(); ++k) {
    if (attached(k)) {
      ++n_in;
      in += comp[k] > 0.5;
    } else {
      out += comp[k] > 0.5;
    }
  }
  EXPECT_GT(in, 0.9 * n_in);  // measured when written: all of it
  EXPECT_EQ(out, 0);
  // The same in full-vector mode: the compensated knots must use their segment's hard iron
  // (with the global one, yaw was 9.2–12.4° on seeds 1–3; now 0.04–0.08°).
  seg.magnetometer.mode = MagMode::kFull;
  const SmootherResult full = Smooth(log, seg);
  EXPECT_GT(full.trajectory.extra.Find("mag_compensated")->mean(), 0.3);
  EXPECT_LT(eval::ScoreOrientation(full.trajectory, s.truth).all.yaw_deg, 0.5);
}

TEST(SmootherSimTest, ALogThatStartsNextToAMagnetStillRatesGood) {
  // Scenario A, calibrated, with a magnet fixed in the world beside the sensor for the first
  // 20 s (an earth-frame field of 0.3 F added there, seen through the true orientation): the
  // start window reads the magnet's field. Issue 15, Done when: it still rates Good (Table 5,
  // RMSE ≤ 2° in roll, pitch and yaw), since the reference comes from the field seen from the
  // most orientations (magnetometer.reference.source "auto").
  OffsetCase c = CalibratedA(1);
  const Vec3 d_E = Vec3(0.25, -0.15, 0.1) * c.F;
  for (int k = 0; k < c.log.size() && c.log.t[k] < 20.0; ++k) {
    c.log.mag.row(k) += (c.sim.truth.q(k).conjugate() * d_E).transpose();
  }
  const SmootherResult r = Smooth(c.log);
  EXPECT_FALSE(r.summary.reference_from_start);
  EXPECT_GT(r.summary.reference_dominant_directions, 2 * r.summary.reference_start_directions);
  EXPECT_NEAR(r.summary.field_magnitude, c.F, 0.02 * c.F);
  const eval::RmseSet e = eval::ScoreOrientation(r.trajectory, c.sim.truth).all;
  EXPECT_LT(e.max_rpy_deg(), kGoodDeg);
  // With the start window as the reference (the paper's protocol), for comparison.
  SmootherParams window;
  window.magnetometer.reference.source = ReferenceSource::kWindow;
  const SmootherResult w = Smooth(c.log, window);
  const eval::RmseSet ew = eval::ScoreOrientation(w.trajectory, c.sim.truth).all;
  EXPECT_GT(ew.yaw_deg, kGoodDeg);  // the premise: the magnet misleads a start-window reference
  std::printf(
      "start next to a magnet: auto yaw %.3f deg (reference from %d vs %d orientations), "
      "window yaw %.3f deg\n",
      e.yaw_deg, r.summary.reference_dominant_directions, r.summary.reference_start_directions,
      ew.yaw_deg);
}

TEST(SmootherSimTest, SelfCalibrationCalibratesARawLogAndLeavesACalibratedOneAlone) {
  // Scenario A as the simulated sensor reads it (hard iron ≈ 10 % F per axis, soft iron 5 %,
  // magnetometer rotated 1.5° per axis against the IMU; sim/sensors.h), smoothed with the
  // defaults: the held-out test must find it uncalibrated and the full fit (with the tilt from
  // the 6-axis pass) must come close to the simulator's calibration and improve on the readings
  // as given, and (issue 15, Done when) come within 0.2° of the same log smoothed with the
  // true calibration. Measured when written (seed 1, accelerometer bias estimated jointly):
  // hard iron within 0.02 µT, R_imu_mag within 0.19°, max roll/pitch/yaw RMSE 0.22° against
  // 0.70° as given and 0.08° with the true calibration.
  const sim::SimOutput s = sim::RunScenario("A", 1);
  const SmootherResult r = Smooth(s.imu);
  ExpectFullSelfCalibrationWithinTarget(s, r);
  const SelfCalibrationReport& sc = r.summary.self_calibration;
  EXPECT_LT(sc.spread_after, 0.5 * sc.spread_before);
  const Calibration& tru = s.true_calibration;
  EXPECT_LT((sc.hard_iron - tru.mag_hard_iron).norm(), 0.01 * tru.field_magnitude);
  ASSERT_TRUE(sc.q_imu_mag.has_value());
  // The raw accelerometer's bias tilts the 6-axis pass's up direction by up to |b_a| / g, and
  // the dip residuals pass that tilt into R_imu_mag; 0.1° on top for the fit itself.
  const double tilt_from_acc_bias_deg = tru.acc_bias.norm() / 9.81 * kRadToDeg;
  EXPECT_LT(sc.q_imu_mag->angularDistance(tru.q_imu_mag) * kRadToDeg, tilt_from_acc_bias_deg + 0.1);
  auto worst = [&](const SmootherResult& x) { return WorstRpyDeg(x, s.truth); };
  SmootherParams as_given;
  as_given.magnetometer.self_calibration.mode = SelfCalibrationMode::kOff;
  const SmootherResult plain = Smooth(s.imu, as_given);
  EXPECT_EQ(plain.summary.self_calibration.decision, "off");
  EXPECT_LT(worst(r), worst(plain));
  EXPECT_TRUE(sc.acc_bias_estimated);
  const ImuLog truly_calibrated = tru.Apply(s.imu);
  std::printf(
      "raw A: self-calibrated %.3f deg, as given %.3f deg, hard iron error %.3f uT, "
      "rotation error %.3f deg\n",
      worst(r), worst(plain), (sc.hard_iron - tru.mag_hard_iron).norm(),
      sc.q_imu_mag->angularDistance(tru.q_imu_mag) * kRadToDeg);
  // The calibrated log: not needed, and the smoothing is the one without the test.
  const ImuLog& calibrated = truly_calibrated;
  const SmootherResult c = Smooth(calibrated);
  EXPECT_EQ(c.summary.self_calibration.decision, "not needed");
  const SmootherResult c_off = Smooth(calibrated, as_given);
  double max_diff = 0.0;
  for (int k = 0; k < calibrated.size(); ++k) {
    max_diff = std::max(max_diff, c.trajectory.q(k).angularDistance(c_off.trajectory.q(k)));
  }
  EXPECT_EQ(max_diff, 0.0);
  // A raw log within one block of the held-out test (8 s < 10 s): not tested, and said why.
  const sim::SimOutput short_raw = sim::RunScenario("A", 1, nlohmann::json::object(), 8.0);
  const SelfCalibrationReport st = Smooth(short_raw.imu).summary.self_calibration;
  EXPECT_EQ(st.decision, "not tested");
  EXPECT_NE(st.reason.find("too short"), std::string::npos) << st.reason;
}

TEST(SmootherSimTest, SelfCalibrationOfALowCoverageRawLogStillComesWithinTwoTenthsOfADegree) {
  // Raw scenario A, seed 3: its rotations cover little of the sphere (direction coverage 0.063,
  // below the calibration tool's 0.08 for the diagonal and full types, which then kept only a
  // hard iron: 2.80°). The self-calibration fits the full model on the log's own orientations
  // (SelfCalibrationParams::fit) and must rate Good within 0.2° of the truly calibrated log
  // (issue 15, Done when; measured when written: 0.189° against 0.039°).
  const sim::SimOutput s = sim::RunScenario("A", 3);
  const SmootherResult r = Smooth(s.imu);
  // The premise: the tool's minimum would refuse this fit.
  EXPECT_LT(r.summary.self_calibration.coverage, 0.08);
  ExpectFullSelfCalibrationWithinTarget(s, r);
}

TEST(SmootherSimTest, SelfCalibrationFindsACalibrationErrorThatSpreadsTheFieldAsLittleAsNoise) {
  // Raw scenario A, seed 5: it turns so little (direction coverage 0.026, gravity coverage of
  // its still samples 0.019, both below the calibration tool's minimums) that its calibration
  // error spreads the held-out magnitude by about as much as the noise does (0.0053 with noise
  // 0.0026): the ellipsoid's 0.0030 is 0.57 of before, but 0.32 beyond the noise
  // (self_calibration.h). Found uncalibrated and fitted in full, it must rate Good within 0.2°
  // of the truly calibrated log (issue 15, Done when; measured when written: 0.203° against
  // 0.024°, and 2.57° when the test took the plain ratio).
  const sim::SimOutput s = sim::RunScenario("A", 5);
  const SmootherResult r = Smooth(s.imu);
  const SelfCalibrationReport& sc = r.summary.self_calibration;
  EXPECT_GT(sc.spread_after, 0.5 * sc.spread_before);  // the premise: the plain ratio says no
  EXPECT_LT(sc.coverage, 0.05);                        // and the tool would refuse every fit
  ExpectFullSelfCalibrationWithinTarget(s, r);
}

TEST(SmootherSimTest, SelfCalibrationCorrectsAGyroScaleThatThePosesDetermine) {
  // The calibration routine (24 static poses, 23 rotations between them) with a gyro 2 % off in
  // scale and 0.5° misaligned (the sensitivity of
  // CalibrateTest.GyroScaleFromRotationsBetweenPoses): the poses' up directions do not follow the
  // gyro's integral, the fitted scale explains it, and the smoothing must come out as good as with
  // the simulator's 0.1 % / 0.1° gyro and clearly better than with the gyro as given. Measured when
  // written, seeds 1 and 2: up mismatch 0.57 / 0.57° → 0.03 / 0.03°; total RMSE 0.15 / 0.18°
  // against 0.72 / 0.64° with the gyro as given and 0.17 / 0.18° with the default gyro (whose
  // mismatch, 0.06 / 0.08°, is "not needed").
  sim::SimParams sp = sim::DefaultSimParams(sim::Scenario::kCalibration);
  Mat3 k;
  k << 1.02, 0.005, -0.004, -0.003, 0.985, 0.005, 0.004, -0.005, 1.01;
  sp.sensor.gyroscope.sensitivity = k;
  SmootherParams as_given;
  as_given.magnetometer.self_calibration.gyro_scale.test = false;
  for (uint64_t seed : {1, 2}) {
    SCOPED_TRACE(seed);
    const sim::SimOutput off_gyro = sim::RunScenario(sim::Scenario::kCalibration, seed, sp);
    const sim::SimOutput good_gyro = sim::RunScenario(sim::Scenario::kCalibration, seed);
    const SmootherResult r = Smooth(off_gyro.imu);
    const GyroScaleReport& g = r.summary.self_calibration.gyro_scale;
    EXPECT_EQ(g.decision, "applied") << g.reason;
    EXPECT_GE(g.rotations, 9);
    EXPECT_LT(g.rms_after_deg, 0.5 * g.rms_before_deg);
    const Mat3& s_true = off_gyro.true_calibration.gyr_scale;
    EXPECT_LT((g.scale - s_true).cwiseAbs().maxCoeff(),
              0.2 * (Mat3::Identity() - s_true).cwiseAbs().maxCoeff());
    const double total = eval::ScoreOrientation(r.trajectory, off_gyro.truth).all.total_deg;
    const double total_as_given =
        eval::ScoreOrientation(Smooth(off_gyro.imu, as_given).trajectory, off_gyro.truth)
            .all.total_deg;
    const SmootherResult good = Smooth(good_gyro.imu);
    const double total_good =
        eval::ScoreOrientation(good.trajectory, good_gyro.truth).all.total_deg;
    EXPECT_EQ(good.summary.self_calibration.gyro_scale.decision, "not needed");
    EXPECT_LT(total, 0.5 * total_as_given);
    EXPECT_LT(total, total_good + 0.05);
    std::printf(
        "seed %d: up mismatch %.3f -> %.3f deg; total %.3f deg, as given %.3f, good gyro %.3f\n",
        static_cast<int>(seed), g.rms_before_deg, g.rms_after_deg, total, total_as_given,
        total_good);
  }
  // Test A rests between too few rotations to tell: not tested, and said why.
  const GyroScaleReport a =
      Smooth(sim::RunScenario("A", 1).imu).summary.self_calibration.gyro_scale;
  EXPECT_EQ(a.decision, "not tested");
  EXPECT_NE(a.reason.find("rotations between static poses"), std::string::npos) << a.reason;
}

TEST(SmootherSimTest, ForcedHardIronStartsFromTheFitAlsoWithAMagnetForAWhile) {
  // An uncalibrated offset of 0.44 F throughout plus a magnet for 15 of 80 s: the sphere fit
  // keeps about 83 % of the readings, too few for the automatic switch, but its centre is the
  // offset, and a forced estimate must start there (starting from zero it ended at a sixth of
  // the offset, yaw 3.3°; found in review).
  OffsetCase c = CalibratedA(1);
  const sim::SimOutput& s = c.sim;
  ImuLog& log = c.log;
  const double F = c.F;
  const Vec3 b = c.b;
  const Vec3 magnet = Vec3(-0.25, 0.3, 0.2) * F;
  log.mag.rowwise() += b.transpose();
  for (int k = 0; k < log.size(); ++k)
    if (log.t[k] >= 40.0 && log.t[k] < 55.0) log.mag.row(k) += magnet.transpose();
  SmootherParams forced;
  forced.magnetometer.hard_iron.policy = HardIronPolicy::kEstimate;
  const SmootherResult r = Smooth(log, forced);
  EXPECT_LT((r.summary.hard_iron_start - b).norm(), 0.01 * F);
  EXPECT_LT((r.summary.hard_iron - b).norm(), 0.01 * F);
  EXPECT_LT(eval::ScoreOrientation(r.trajectory, s.truth).all.yaw_deg, 0.5);
}

TEST(SmootherSimTest, ForcedHardIronAfterALongRest) {
  // Test A held still for another 120 s at the end, with the 0.44 F offset: without thinning
  // the readings by direction, the rest's many copies of one direction diluted the sphere fit's
  // coverage, the estimate started from zero and yaw reached 1.1–48.8° (seeds 1–3; found in
  // review).
  OffsetCase c = CalibratedA(2, 200.0);
  c.log.mag.rowwise() += c.b.transpose();
  SmootherParams forced;
  forced.magnetometer.hard_iron.policy = HardIronPolicy::kEstimate;
  const SmootherResult r = Smooth(c.log, forced);
  EXPECT_LT((r.summary.hard_iron_start - c.b).norm(), 0.01 * c.F);
  EXPECT_LT((r.summary.hard_iron - c.b).norm(), 0.01 * c.F);
  EXPECT_LT(eval::ScoreOrientation(r.trajectory, c.sim.truth).all.yaw_deg, 0.5);
}

TEST(SmootherSimTest, ForcedHardIronFromZeroWithLittleRotation) {
  // The alignment procedure with ±40° instead of ±60°, calibrated, plus an offset of 0.05 F
  // (about trial 27's phone, 1.6 µT of 46): the readings cover too few directions for the
  // sphere fit, so the forced estimate starts from zero and has to find the offset from the
  // field's direction against the tilt. With heading residuals and the magnitude of slow knots
  // only (before 2026-12-13) it got 0.017–0.030 F of it wrong and yaw 1.2–3.1° (measured on
  // seeds 1–3; the test runs 1 and 2);
  // with the full vector (heading-only wrapped) 0.007–0.008 F and 0.17–0.59°. Off: 1.7–4.0°.
  for (uint64_t seed : {1, 2}) {
    const sim::SimOutput s = sim::RunScenario(
        "alignment", seed, {{"scenario", {{"alignment", {{"amplitude_deg", 40.0}}}}}});
    ImuLog log = s.true_calibration.Apply(s.imu);
    double F = 0.0;
    for (int k = 0; k < 100; ++k) F += log.mag.row(k).norm() / 100.0;
    const Vec3 b = Vec3(0.6, -0.5, 0.62).normalized() * 0.05 * F;
    log.mag.rowwise() += b.transpose();
    SmootherParams forced;
    forced.magnetometer.hard_iron.policy = HardIronPolicy::kEstimate;
    const SmootherResult on = Smooth(log, forced);
    const SmootherResult off = Smooth(log, SmootherParams());
    EXPECT_EQ(on.summary.hard_iron_start, Vec3::Zero()) << "seed " << seed;  // fit refused
    EXPECT_LT((on.summary.hard_iron - b).norm(), 0.012 * F) << "seed " << seed;
    const double yaw_on = eval::ScoreOrientation(on.trajectory, s.truth).all.yaw_deg;
    EXPECT_LT(yaw_on, 1.0) << "seed " << seed;
    EXPECT_LT(yaw_on, 0.5 * eval::ScoreOrientation(off.trajectory, s.truth).all.yaw_deg)
        << "seed " << seed;
  }
}

TEST(SmootherSimTest, JointSoftIronRemovesAnUncorrectedEllipsoid) {
  // Test A calibrated with the simulator's true calibration except its soft iron (the sensor
  // model's ellipsoid, scale std 5 %, off-diagonal 2 %), so the log reads
  // m = (R A_true Rᵀ)⁻¹ m_true with R the magnetometer-to-IMU rotation. soft_iron.estimate must
  // recover that correction up to its isotropic scale (trace 3) and yaw must come back to the
  // clean log's, without touching roll and pitch (heading-only). Measured when written, seeds
  // 1–3: yaw 0.94 / 0.76 / 0.89° uncorrected, hard iron alone 0.36 / 2.01 / 1.64°, with the soft
  // iron 0.085 / 0.113 / 0.076° (clean log 0.079 / 0.063 / 0.039°); correction error at most
  // 0.0024 against a distortion of 0.033–0.041.
  for (uint64_t seed : {1, 2}) {
    const sim::SimOutput s = sim::RunScenario("A", seed);
    Calibration cal = s.true_calibration;
    cal.mag_soft_iron.setIdentity();
    const ImuLog log = cal.Apply(s.imu);
    const Mat3 R = s.true_calibration.q_imu_mag.toRotationMatrix();
    Mat3 expected = R * s.true_calibration.mag_soft_iron * R.transpose();
    expected *= 3.0 / expected.trace();
    ASSERT_GT((expected - Mat3::Identity()).cwiseAbs().maxCoeff(), 0.02);  // a real distortion
    // The joint soft iron alone: with the self-calibration, the readings would be corrected
    // before the smoothing (below).
    SmootherParams as_given;
    as_given.magnetometer.self_calibration.mode = SelfCalibrationMode::kOff;
    SmootherParams soft = as_given;
    soft.magnetometer.soft_iron.estimate = true;
    const SmootherResult on = Smooth(log, soft);
    const SmootherResult off = Smooth(log, as_given);
    EXPECT_TRUE(on.summary.soft_iron_estimated);
    EXPECT_GT(on.summary.mag_direction_coverage, 0.05);  // test A rotates in all directions
    EXPECT_TRUE(on.summary.hard_iron_estimated);         // implied
    EXPECT_LT((on.summary.soft_iron - expected).cwiseAbs().maxCoeff(), 0.005) << "seed " << seed;
    const eval::OrientationMetrics m_on = eval::ScoreOrientation(on.trajectory, s.truth);
    const eval::OrientationMetrics m_off = eval::ScoreOrientation(off.trajectory, s.truth);
    EXPECT_LT(m_on.all.yaw_deg, 0.2) << "seed " << seed;
    EXPECT_LT(m_on.all.yaw_deg, 0.25 * m_off.all.yaw_deg) << "seed " << seed;
    EXPECT_NEAR(m_on.all.roll_deg, m_off.all.roll_deg, 0.01) << "seed " << seed;
    EXPECT_NEAR(m_on.all.pitch_deg, m_off.all.pitch_deg, 0.01) << "seed " << seed;
    EXPECT_FALSE(off.summary.soft_iron_estimated);
    EXPECT_EQ(off.summary.soft_iron, Mat3::Identity());
    // With the defaults, the held-out test finds the ellipsoid beyond the noise and the
    // self-calibration removes it (measured when written, seeds 1 and 2: spread 0.0043 /
    // 0.0051 → 0.0028 at noise 0.0027 / 0.0028, a plain ratio of 0.65 / 0.55; yaw 0.087° both).
    const SmootherResult by_default = Smooth(log);
    EXPECT_EQ(by_default.summary.self_calibration.decision, "applied")
        << by_default.summary.self_calibration.reason;
    const SelfCalibrationReport& sc = by_default.summary.self_calibration;
    const double yaw_by_default =
        eval::ScoreOrientation(by_default.trajectory, s.truth).all.yaw_deg;
    EXPECT_LT(yaw_by_default, 0.2) << "seed " << seed;
    std::printf(
        "seed %d: held-out spread %.4f -> %.4f, noise %.4f; yaw %.3f deg by default, %.3f as "
        "given, %.3f with the joint soft iron\n",
        static_cast<int>(seed), sc.spread_before, sc.spread_after, sc.noise_spread, yaw_by_default,
        m_off.all.yaw_deg, m_on.all.yaw_deg);
  }
}

TEST(SmootherSimTest, SoftIronStaysOffWithoutRotation) {
  // Test D (a static sensor, an iron object brought near): the clean knots cover no field
  // directions, so soft_iron.estimate must not switch the soft iron on; unguarded its 5
  // parameters absorbed the disturbance and yaw went from 0.01–0.02° to 6.9–8.6° (seeds 1–3,
  // found in review).
  for (uint64_t seed : {1, 2}) {
    const SimRun& plain = Smoothed("D", seed);
    const SimRun& r =
        Smoothed("D", seed, {{"magnetometer", {{"soft_iron", {{"estimate", true}}}}}});
    EXPECT_FALSE(r.result.summary.soft_iron_estimated) << "seed " << seed;
    EXPECT_EQ(r.result.summary.soft_iron, Mat3::Identity()) << "seed " << seed;
    EXPECT_LT(r.result.summary.mag_direction_coverage, 0.05) << "seed " << seed;
    const double yaw = eval::ScoreOrientation(r.result.trajectory, r.sim.truth).all.yaw_deg;
    EXPECT_LT(yaw, 0.1) << "seed " << seed;
    EXPECT_LT(yaw,
              eval::ScoreOrientation(plain.result.trajectory, plain.sim.truth).all.yaw_deg + 0.02)
        << "seed " << seed;
  }
}

TEST(SmootherSimTest, AutomaticHardIronStaysOffOnCalibratedLogs) {
  // The simulator's calibrated logs, including the disturbed E tests whose field at P2 is
  // 0.91–1.13 F and ~30° off: the sphere fit either finds no centre far from zero or is refused.
  for (const std::string scenario : {"A", "E30", "E60"}) {
    for (uint64_t seed : {1, 2}) {
      const SimRun& r = Smoothed(scenario, seed,
                                 {{"magnetometer", {{"hard_iron", {{"policy", "auto_sphere"}}}}}});
      EXPECT_FALSE(r.result.summary.hard_iron_auto) << scenario << " seed " << seed;
      EXPECT_FALSE(r.result.summary.hard_iron_estimated) << scenario << " seed " << seed;
    }
  }
}

// --- Per-knot orientation covariance (compute_covariance) ---

/// The simulator's own noise model (sim/sensors.h defaults) as smoother parameters: gyro white
/// noise 0.01 °/s/√Hz, bias random walk 1e-4 °/s/√s, accelerometer 200 µg/√Hz, and no rate
/// error (the true calibration removes scale and misalignment).
nlohmann::json TrueNoiseParams() {
  return {{"noise",
           {{"gyr_noise_density", 0.01 * kDegToRad},
            {"gyr_rate_error", 0.0},
            {"acc_noise_density", 200e-6 * 9.80665}}},
          {"gyroscope", {{"bias_random_walk", 1e-4 * kDegToRad}}},
          {"compute_covariance", true}};
}

/// Normalised squared errors of the knots, e_i = Log(q_true ⊗ q_est⁻¹) (earth-frame rotation
/// vector, the covariance's frame): the whole 3-vector, the tilt part (x, y) and yaw (z).
struct KnotNees {
  std::vector<double> full, tilt, yaw_err2, yaw_var;
  std::vector<bool> mag_disturbed;
};

KnotNees KnotErrors(const SimRun& r) {
  const SmootherResult& res = r.result;
  const int nk = static_cast<int>(res.knot_covariance.size());
  const int K = res.summary.knot_interval;
  const VecX* flag = res.trajectory.extra.Find("mag_disturbed");
  KnotNees e;
  for (int i = 0; i < nk; ++i) {
    const int k = std::min(i * K, r.calibrated.size() - 1);
    EXPECT_EQ(r.calibrated.t[k], res.knot_t[i]) << "knot " << i;
    const Mat3& C = res.knot_covariance[i];
    EXPECT_LT((C - C.transpose()).norm(), 1e-12 * C.norm());
    const Vec3 err = QuatLog(r.sim.truth.q(k) * res.trajectory.q(k).conjugate());
    e.full.push_back(err.dot(C.ldlt().solve(err)));
    const Eigen::Matrix2d Ct = C.topLeftCorner<2, 2>();
    e.tilt.push_back(err.head<2>().dot(Ct.ldlt().solve(err.head<2>())));
    e.yaw_err2.push_back(err.z() * err.z());
    e.yaw_var.push_back(C(2, 2));
    e.mag_disturbed.push_back((*flag)[k] > 0.5);
  }
  return e;
}

double Mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / v.size();
}

TEST(SmootherSimTest, KnotCovarianceMatchesTheTiltErrorUnderTheSimulatorsNoise) {
  // With the smoother told the simulator's noise, the tilt part of the knot covariance must
  // describe the actual tilt error: the mean normalised squared error of a consistent 2-dof
  // estimate is 2 (χ²₂). The errors are correlated over tens of seconds, so one log holds few
  // independent samples and its mean scatters (measured on seeds 1–6: 1.94, 1.22, 0.99, 0.74,
  // 0.97, 0.67: consistent to within a factor of two, on the conservative side). The bound is
  // on the mean over seeds 1–3 (measured 1.38) and excludes a covariance wrong by a factor of
  // 4 either way (the tangent-space scaling). Yaw is not consistent even here: it is as good
  // as the magnetometer model, whose per-sample error is deliberately loose.
  double sum = 0.0;
  for (uint64_t seed : {1, 2, 3}) {
    SCOPED_TRACE(seed);
    const SimRun& r = Smoothed("A", seed, TrueNoiseParams());
    ASSERT_EQ(static_cast<int>(r.result.knot_covariance.size()), r.result.summary.num_knots);
    ASSERT_EQ(r.result.knot_t.size(), r.result.summary.num_knots);
    sum += Mean(KnotErrors(r).tilt);
  }
  EXPECT_GT(sum / 3.0, 0.7);
  EXPECT_LT(sum / 3.0, 4.0);
}

TEST(SmootherSimTest, KnotCovarianceIsConservativeWithDefaultsAndLeavesTheEstimate) {
  // The default noise densities are loose on purpose (smoother.h), so the default covariance
  // overstates the error: the mean normalised squared error is well below χ²₃'s 3 (measured:
  // 0.06 on A, 0.11 on E60; largest single knot 0.39), below 1 here, and at least 99 % of the
  // knots lie within the 99 % χ²₃ bound (11.34). (A covariance 25x too small would fail the
  // first; the true-noise test above is the sharp one.)
  for (const char* scenario : {"A", "E60"}) {
    SCOPED_TRACE(scenario);
    const SimRun& with = Smoothed(scenario, 1, {{"compute_covariance", true}});
    const SimRun& without = Smoothed(scenario, 1);
    const KnotNees e = KnotErrors(with);
    ASSERT_FALSE(e.full.empty());
    EXPECT_LT(Mean(e.full), 1.0);
    const double inside =
        std::count_if(e.full.begin(), e.full.end(), [](double x) { return x <= 11.34; }) /
        static_cast<double>(e.full.size());
    EXPECT_GE(inside, 0.99);
    // Asking for the covariance does not change the estimate.
    EXPECT_LT(
        (with.result.trajectory.q_wxyz - without.result.trajectory.q_wxyz).cwiseAbs().maxCoeff(),
        1e-12);
    EXPECT_TRUE(without.result.knot_covariance.empty());
  }
}

TEST(SmootherSimTest, KnotYawUncertaintyGrowsWhileTheMagnetometerIsRejected) {
  // E60: the magnetometer is rejected for the disturbed minute and the heading is carried by
  // the gyro alone, so the yaw variance there must exceed that of the clean knots. Measured:
  // 2.25x on seeds 1 and 2 (yaw std 1.19° against 0.80°).
  for (uint64_t seed : {1, 2}) {
    SCOPED_TRACE(seed);
    const KnotNees e = KnotErrors(Smoothed("E60", seed, {{"compute_covariance", true}}));
    double in = 0.0, out = 0.0;
    int n_in = 0, n_out = 0;
    for (size_t i = 0; i < e.yaw_var.size(); ++i) {
      (e.mag_disturbed[i] ? in : out) += e.yaw_var[i];
      ++(e.mag_disturbed[i] ? n_in : n_out);
    }
    ASSERT_GT(n_in, 100);
    ASSERT_GT(n_out, 100);
    EXPECT_GT((in / n_in) / (out / n_out), 1.5);
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds, SmootherSimHardIronTest, ::testing::Values(1, 2),
                         [](const ::testing::TestParamInfo<uint64_t>& i) {
                           return "seed" + std::to_string(i.param);
                         });

}  // namespace
}  // namespace mimu::smoother
