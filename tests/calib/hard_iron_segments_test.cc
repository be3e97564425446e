// Hard-iron segments (calib/hard_iron_segments.h, core/types.h MagHardIronSegment, the
// calibration JSON's hard_iron_segments): on the simulated calibration routine with a hard-iron
// step for a middle stretch (a magnet attached), against the simulator's truth; hand-made cases
// of Apply, the JSON and its refusals; BROAD's attached-magnet trials against the undisturbed
// trials' level (skipped without the data).
#include "calib/hard_iron_segments.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "calib/calibrate.h"
#include "core/conventions.h"
#include "core/error.h"
#include "core/io/broad_mat.h"
#include "core/io/json_io.h"
#include "eval/calibration_json.h"
#include "sim/scenarios.h"
#include "tests/core/expect_error.h"
#include "tests/test_util.h"

namespace mimu::calib {
namespace {

using mimu::testing::ExpectErrorContains;

/// The simulated routine with its raw magnetometer given the hard iron b + step for
/// t in [t0, t1] (through Calibration::Invert with one segment, so Invert's segments are what
/// makes the step).
struct SteppedLog {
  sim::SimOutput sim;
  Calibration truth;  ///< the true calibration with the segment
};

SteppedLog MakeStepped(uint64_t seed, const Vec3& step, double t0_frac, double t1_frac) {
  SteppedLog s;
  s.sim = sim::RunScenario(sim::Scenario::kCalibration, seed);
  const ImuLog ideal = s.sim.true_calibration.Apply(s.sim.imu);
  s.truth = s.sim.true_calibration;
  const double T = s.sim.imu.t[s.sim.imu.size() - 1];
  s.truth.mag_hard_iron_segments.push_back(
      {t0_frac * T, t1_frac * T, s.truth.mag_hard_iron + step});
  const ImuLog raw = s.truth.Invert(ideal);
  s.sim.imu.mag = raw.mag;
  return s;
}

/// std/mean of |m| over the finite readings.
double NormSpread(const MatX3& m) {
  double s = 0.0, s2 = 0.0;
  int n = 0;
  for (int i = 0; i < m.rows(); ++i) {
    if (!m.row(i).allFinite()) continue;
    const double v = m.row(i).norm();
    s += v;
    s2 += v * v;
    ++n;
  }
  const double mean = s / n;
  return std::sqrt((s2 / n - mean * mean) * n / (n - 1)) / mean;
}

// A 20 µT step (a magnet a few cm away; BROAD's 2 cm magnet moves |m| by 6–14 µT) over the
// middle third of the routine: both change points within 1 s (the step is instantaneous, and a
// held pose shows it in the norm at once; 1 s is a pose hold and a half of a move), and each
// segment's hard iron within 1 % of the field of the truth (the single calibration's target is
// 0.3 %, issue 13; a segment has a third of the routine's poses, and the step segment's soft iron
// comes from another segment).
TEST(HardIronSegmentsTest, StepInTheMiddleIsFoundAndEachSegmentRecovered) {
  const Vec3 step(15.0, -10.0, 8.0);
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const SteppedLog s = MakeStepped(seed, step, 1.0 / 3.0, 2.0 / 3.0);
    const CalibrationResult r = CalibrateFromLog(s.sim.imu, {});
    ASSERT_TRUE(r.segments.has_value());
    const HardIronSegmentation& h = *r.segments;
    std::printf("seed %llu: %s; %zu segments, %zu change points, noise scale %.2f\n",
                static_cast<unsigned long long>(seed), h.why.c_str(), h.segments.size(),
                h.change_times_s.size(), h.noise_scale);
    ASSERT_TRUE(h.used) << h.why;
    ASSERT_EQ(h.change_times_s.size(), 2u);
    const MagHardIronSegment& truth_seg = s.truth.mag_hard_iron_segments[0];
    std::printf("  change points %.3f s, %.3f s (truth %.3f s, %.3f s)\n", h.change_times_s[0],
                h.change_times_s[1], truth_seg.t_start_s, truth_seg.t_end_s);
    EXPECT_NEAR(h.change_times_s[0], truth_seg.t_start_s, 1.0);
    EXPECT_NEAR(h.change_times_s[1], truth_seg.t_end_s, 1.0);
    ASSERT_EQ(r.calibration.mag_hard_iron_segments.size(), 3u);
    const double F = s.sim.true_calibration.field_magnitude > 0.0
                         ? s.sim.true_calibration.field_magnitude
                         : r.calibration.field_magnitude;
    for (size_t k = 0; k < h.segments.size(); ++k) {
      const HardIronSegmentFit& f = h.segments[k];
      const double mid = 0.5 * (f.t_start_s + f.t_end_s);
      const Vec3 b_true = s.truth.MagHardIronAt(mid);
      // The soft iron's overall scale is not observable (trace 3): compare A·b, the offset of
      // the calibrated readings, scaled to the truth's A.
      const double err =
          (r.calibration.mag_soft_iron * f.hard_iron - s.truth.mag_soft_iron * b_true).norm();
      std::printf(
          "  segment %zu: t %.1f-%.1f s, %s, |A b - A_true b_true| %.3f (F %.1f), "
          "spread %.3f -> %.3f %%\n",
          k, f.t_start_s, f.t_end_s, f.method.c_str(), err, F, 100 * f.norm_spread_before,
          100 * f.norm_spread_after);
      EXPECT_LT(err, 0.01 * F) << "segment " << k;
    }
    // Applied with its segments the calibration brings the norm spread to the clean level.
    const double after = NormSpread(r.calibration.Apply(s.sim.imu).mag);
    const double clean = NormSpread(
        s.sim.true_calibration.Apply(sim::RunScenario(sim::Scenario::kCalibration, seed).imu).mag);
    std::printf("  norm spread applied %.3f %% (true calibration on the unstepped log %.3f %%)\n",
                100 * after, 100 * clean);
    EXPECT_LT(after, 2.0 * clean + 0.002);
  }
}

// One constant hard iron: no segments, and the calibration is exactly the one without them.
TEST(HardIronSegmentsTest, ConstantHardIronGivesNoSegments) {
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const sim::SimOutput sim = sim::RunScenario(sim::Scenario::kCalibration, seed);
    const CalibrationResult r = CalibrateFromLog(sim.imu, {});
    ASSERT_TRUE(r.segments.has_value());
    EXPECT_FALSE(r.segments->used) << r.segments->why;
    EXPECT_TRUE(r.calibration.mag_hard_iron_segments.empty());
    CalibrateOptions off;
    off.hard_iron_segments = HardIronSegmentsMode::kOff;
    const CalibrationResult r0 = CalibrateFromLog(sim.imu, off);
    EXPECT_FALSE(r0.segments.has_value());
    EXPECT_EQ(r.calibration.mag_hard_iron, r0.calibration.mag_hard_iron);
    EXPECT_EQ(r.calibration.mag_soft_iron, r0.calibration.mag_soft_iron);
    EXPECT_EQ(io::ToJson(r.calibration), io::ToJson(r0.calibration));
  }
}

// With segments off the step stays one hard iron (and the norm spread stays large).
TEST(HardIronSegmentsTest, OffKeepsOneHardIron) {
  const SteppedLog s = MakeStepped(1, Vec3(15.0, -10.0, 8.0), 1.0 / 3.0, 2.0 / 3.0);
  CalibrateOptions off;
  off.hard_iron_segments = HardIronSegmentsMode::kOff;
  try {
    const CalibrationResult r = CalibrateFromLog(s.sim.imu, off);
    EXPECT_TRUE(r.calibration.mag_hard_iron_segments.empty());
  } catch (const Error&) {
    SUCCEED();  // refused is also one hard iron
  }
}

// Hand-derived: the gyro-aided estimate of a sensor turning about two axes in a constant field
// with offset c recovers c exactly (no noise), and about one axis only is singular.
TEST(HardIronSegmentsTest, GyroAidedEstimateOnAHandMadeRotation) {
  const int n = 2000;
  const double dt = 0.01;
  const Vec3 h_E(20.0, 5.0, -40.0), c(12.0, -7.0, 30.0);
  VecX t(n);
  MatX3 gyr(n, 3), u(n, 3), gyr1(n, 3), u1(n, 3);
  Quat q = Quat::Identity(), q1 = Quat::Identity();
  for (int k = 0; k < n; ++k) {
    t[k] = k * dt;
    const Vec3 w(0.8 * std::sin(0.5 * t[k]), 0.6 * std::cos(0.3 * t[k]), 0.2);
    const Vec3 w1(0.0, 0.0, 0.9);
    if (k > 0) {
      q = IntegrateGyroStep(q, w, dt);
      q1 = IntegrateGyroStep(q1, w1, dt);
    }
    gyr.row(k) = w.transpose();
    gyr1.row(k) = w1.transpose();
    u.row(k) = (QuatToMatrix(q).transpose() * h_E + c).transpose();
    u1.row(k) = (QuatToMatrix(q1).transpose() * h_E + c).transpose();
  }
  const GyroAidedHardIron g = EstimateGyroAidedHardIron(t, gyr, u, 0, n - 1, 25);
  ASSERT_TRUE(g.ok);
  EXPECT_LT((g.c - c).norm(), 1e-6);
  const GyroAidedHardIron g1 = EstimateGyroAidedHardIron(t, gyr1, u1, 0, n - 1, 25);
  EXPECT_TRUE(!g1.ok || g1.conditioning < 1e-9);
}

// χ²₃: survival at its known quantiles (median 2.366, 95 % 7.815, 99.9 % 16.27).
TEST(HardIronSegmentsTest, ChiSquareThreeQuantiles) {
  EXPECT_NEAR(ChiSquare3Survival(2.365974), 0.5, 1e-6);
  EXPECT_NEAR(ChiSquare3Quantile(0.05), 7.8147, 1e-3);
  EXPECT_NEAR(ChiSquare3Quantile(0.001), 16.266, 1e-3);
}

Calibration TwoSegments() {
  Calibration c;
  c.mag_hard_iron = Vec3(1.0, 2.0, 3.0);
  c.mag_soft_iron << 1.1, 0.05, 0.0, 0.05, 0.9, 0.0, 0.0, 0.0, 1.0;
  c.q_imu_mag = QuatExp(Vec3(0.1, 0.0, -0.2));
  c.mag_hard_iron_segments = {{10.0, 20.0, Vec3(11.0, -4.0, 7.0)},
                              {30.0, 40.0, Vec3(-5.0, 6.0, 0.5)}};
  return c;
}

// Apply: each sample with its segment's hard iron, the top-level one outside (ends inclusive).
TEST(HardIronSegmentsTest, ApplyUsesTheSegmentOfEachSampleTime) {
  const Calibration c = TwoSegments();
  ImuLog raw;
  const std::vector<double> times = {0.0, 10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 40.5};
  const int n = static_cast<int>(times.size());
  raw.t.resize(n);
  raw.gyr = MatX3::Zero(n, 3);
  raw.acc = MatX3::Zero(n, 3);
  raw.mag.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    raw.t[i] = times[static_cast<size_t>(i)];
    raw.mag.row(i) << 30.0 + i, -20.0, 10.0 * i;
  }
  const ImuLog cal = c.Apply(raw);
  const Mat3 M = QuatToMatrix(c.q_imu_mag) * c.mag_soft_iron;
  const std::vector<Vec3> expected_b = {c.mag_hard_iron,
                                        c.mag_hard_iron_segments[0].hard_iron,
                                        c.mag_hard_iron_segments[0].hard_iron,
                                        c.mag_hard_iron_segments[0].hard_iron,
                                        c.mag_hard_iron,
                                        c.mag_hard_iron_segments[1].hard_iron,
                                        c.mag_hard_iron_segments[1].hard_iron,
                                        c.mag_hard_iron};
  for (int i = 0; i < n; ++i) {
    const Vec3 want = M * (raw.mag.row(i).transpose() - expected_b[static_cast<size_t>(i)]);
    EXPECT_LT((cal.mag.row(i).transpose() - want).norm(), 1e-12) << "sample " << i;
  }
  // Invert undoes Apply sample by sample.
  EXPECT_LT((c.Invert(cal).mag - raw.mag).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(HardIronSegmentsTest, JsonRoundTripWithSegments) {
  const Calibration c = TwoSegments();
  const io::Json j = io::ToJson(c);
  ASSERT_TRUE(j["magnetometer"].contains("hard_iron_segments"));
  EXPECT_EQ(j["magnetometer"]["hard_iron_segments"][1]["t_start_s"].get<double>(), 30.0);
  const Calibration back = io::CalibrationFromJson(j, "c.json");
  ASSERT_EQ(back.mag_hard_iron_segments.size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(back.mag_hard_iron_segments[k].t_start_s, c.mag_hard_iron_segments[k].t_start_s);
    EXPECT_EQ(back.mag_hard_iron_segments[k].t_end_s, c.mag_hard_iron_segments[k].t_end_s);
    EXPECT_EQ(back.mag_hard_iron_segments[k].hard_iron, c.mag_hard_iron_segments[k].hard_iron);
  }
  // Without segments the key is absent, and version 2 files are read.
  EXPECT_FALSE(io::ToJson(Calibration())["magnetometer"].contains("hard_iron_segments"));
  io::Json v2 = j;
  v2["version"] = 2;
  EXPECT_EQ(io::CalibrationFromJson(v2, "c.json").mag_hard_iron_segments.size(), 2u);
  v2["version"] = 3;
  ExpectErrorContains([&] { io::CalibrationFromJson(v2, "c.json"); }, {"c.json", "newer"});
}

TEST(HardIronSegmentsTest, MalformedSegmentsAreRejected) {
  const io::Json good = io::ToJson(TwoSegments());
  auto with = [&](const io::Json& segs) {
    io::Json j = good;
    j["magnetometer"]["hard_iron_segments"] = segs;
    return j;
  };
  auto seg = [](double a, double b) {
    return io::Json{{"t_start_s", a}, {"t_end_s", b}, {"hard_iron", {1.0, 2.0, 3.0}}};
  };
  ExpectErrorContains(
      [&] {
        io::CalibrationFromJson(with(io::Json::array({seg(0, 10), seg(5, 20)})), "c.json");
      },
      {"c.json", "hard_iron_segments", "segment 1", "overlap"});
  ExpectErrorContains(
      [&] {
        io::CalibrationFromJson(with(io::Json::array({seg(20, 30), seg(0, 10)})), "c.json");
      },
      {"c.json", "hard_iron_segments", "segment 1", "sorted"});
  ExpectErrorContains(
      [&] { io::CalibrationFromJson(with(io::Json::array({seg(10, 5)})), "c.json"); },
      {"c.json", "segment 0", "before t_start_s"});
  // A non-finite number (a caller's JSON value; the file parser refuses 1e999 itself).
  ExpectErrorContains(
      [&] {
        io::CalibrationFromJson(
            with(io::Json::array({seg(0.0, std::numeric_limits<double>::infinity())})), "c.json");
      },
      {"c.json", "segment 0", "non-finite"});
  ExpectErrorContains(
      [&] {
        io::CalibrationFromJson(with(io::Json::array({{{"t_start_s", 0.0}, {"t_end_s", 1.0}}})),
                                "c.json");
      },
      {"c.json", "hard_iron_segments[0]", "missing 'hard_iron'"});
  ExpectErrorContains([&] { io::CalibrationFromJson(with(io::Json::object()), "c.json"); },
                      {"c.json", "hard_iron_segments", "array"});
  ExpectErrorContains(
      [&] {
        io::CalibrationFromJson(
            with(io::Json::array({{{"t_start_s", 0.0}, {"t_end_s", 1.0}, {"hard_iron", {1, 2}}}})),
            "c.json");
      },
      {"c.json", "hard_iron_segments[0]", "hard_iron", "array of 3"});
}

// calib.json: version 2 and the segments' diagnostics when segments are used; version 1 and a
// "none" diagnosis otherwise.
TEST(HardIronSegmentsTest, CalibJsonListsTheSegments) {
  const SteppedLog s = MakeStepped(1, Vec3(15.0, -10.0, 8.0), 1.0 / 3.0, 2.0 / 3.0);
  const CalibrationResult r = CalibrateFromLog(s.sim.imu, {});
  ASSERT_TRUE(r.segments && r.segments->used) << (r.segments ? r.segments->why : "");
  const io::Json j = eval::CalibrationResultToJson(r, {}, "imu.csv");
  EXPECT_EQ(j["version"].get<int>(), 2);
  EXPECT_EQ(j["magnetometer"]["hard_iron_segments"].size(), r.segments->segments.size());
  const io::Json& d = j["diagnostics"]["hard_iron_segments"];
  EXPECT_TRUE(d["used"].get<bool>());
  EXPECT_EQ(d["segments"].size(), r.segments->segments.size());
  EXPECT_TRUE(d["segments"][0].contains("norm_spread_after"));
  const std::string summary = eval::CalibrationSummary(r);
  EXPECT_NE(summary.find("hard-iron segments: 3"), std::string::npos) << summary;
  // The written calibration reads back with its segments.
  EXPECT_EQ(io::CalibrationFromJson(j, "calib.json").mag_hard_iron_segments.size(), 3u);

  const CalibrationResult r1 =
      CalibrateFromLog(sim::RunScenario(sim::Scenario::kCalibration, 1).imu, {});
  const io::Json j1 = eval::CalibrationResultToJson(r1, {}, "imu.csv");
  EXPECT_EQ(j1["version"].get<int>(), 1);
  EXPECT_FALSE(j1["diagnostics"]["hard_iron_segments"]["used"].get<bool>());
}

/// A BROAD trial calibrated from itself (accelerometer off: the trials hold no static poses
/// in several tilts) with hard-iron segments auto.
CalibrationResult CalibrateBroad(const std::string& stem) {
  const ImuLog log = io::ReadBroadImu(testing::BroadTrialPath(stem));
  CalibrateOptions o;
  o.accelerometer = false;
  return CalibrateFromLog(log, o);
}

// Issue 13: on the attached-magnet trials, calibrating from the trial itself brings the norm
// spread down to the level of the undisturbed trials (1.7–1.9 %, docs/tuning.md; 2.0 % here as
// the upper end of that level), which one hard iron does not (19.9 %, and refused). The spread
// is over the segments' readings: the transients (the magnet handled by hand while attached or
// removed) fit no constant hard iron; they are marked and must stay short (under 10 % of the
// trial: a few seconds per handling).
TEST(HardIronSegmentsTest, BroadAttachedMagnetTrialsComeDownToTheUndisturbedLevel) {
  for (const char* stem :
       {"33_disturbed_attached_magnet_2cm", "35_disturbed_attached_magnet_4cm"}) {
    if (!testing::BroadAvailable(stem)) {
      GTEST_SKIP() << "BROAD trial " << stem << " not found in " << testing::BroadDir()
                   << " (set MIMU_BROAD_DIR)";
    }
    const ImuLog log = io::ReadBroadImu(testing::BroadTrialPath(stem));
    const CalibrationResult r = CalibrateBroad(stem);
    ASSERT_TRUE(r.segments.has_value());
    const HardIronSegmentation& h = *r.segments;
    double transient_s = 0.0;
    for (const auto& t : h.transients) transient_s += t.second - t.first;
    const double duration = log.t[log.size() - 1] - log.t[0];
    std::printf(
        "%s: %s; %zu segments, spread over them %.3f %%, transients %.1f s of %.1f s, "
        "all readings %.3f %%\n",
        stem, h.why.c_str(), h.segments.size(), 100 * h.norm_spread_segmented, transient_s,
        duration, 100 * NormSpread(r.calibration.Apply(log).mag));
    ASSERT_TRUE(h.used) << stem << ": " << h.why;
    EXPECT_GE(h.segments.size(), 2u) << stem;
    EXPECT_LT(h.norm_spread_segmented, 0.020) << stem;
    EXPECT_LT(transient_s, 0.1 * duration) << stem;
  }
}

// The undisturbed trials keep one hard iron: 02 fitted as before, 07 refused as before.
TEST(HardIronSegmentsTest, BroadUndisturbedTrialsKeepOneHardIron) {
  const char* fitted = "02_undisturbed_slow_rotation_B";
  const char* refused = "07_undisturbed_fast_rotation_B";
  if (!testing::BroadAvailable(fitted) || !testing::BroadAvailable(refused)) {
    GTEST_SKIP() << "BROAD trials 02/07 not found in " << testing::BroadDir()
                 << " (set MIMU_BROAD_DIR)";
  }
  const CalibrationResult r = CalibrateBroad(fitted);
  ASSERT_TRUE(r.segments.has_value());
  EXPECT_FALSE(r.segments->used) << r.segments->why;
  EXPECT_TRUE(r.calibration.mag_hard_iron_segments.empty());
  EXPECT_THROW(CalibrateBroad(refused), Error);
}

}  // namespace
}  // namespace mimu::calib
