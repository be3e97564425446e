// The BROAD diagnostics on hand cases and simulated misalignments: the sample shift, the
// time shift, the constant-misalignment fit and the VQF reference table.
#include "eval/broad_diagnostics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "core/conventions.h"
#include "eval/broad_reference.h"
#include "sim/scenarios.h"

namespace mimu::eval {
namespace {

/// n samples at 100 Hz rotating about a tilted, turning axis (varied orientations, so both
/// rotations of the misalignment fit are observable).
Trajectory Tumbling(int n) {
  Trajectory tr;
  tr.t.resize(n);
  tr.q_wxyz.resize(n, 4);
  tr.gyr_bias = MatX3::Zero(n, 3);
  for (int k = 0; k < n; ++k) {
    const double t = 0.01 * k;
    tr.t[k] = t;
    tr.set_q(k, QuatExp(Vec3(0.9 * std::sin(0.7 * t), 0.6 * std::cos(0.4 * t), 1.3 * t)));
  }
  return tr;
}

double AngleDeg(const Quat& a, const Quat& b) {
  return QuatLog(a * b.conjugate()).norm() * kRadToDeg;
}

TEST(BroadDiagnosticsTest, ShiftedBySamplesClampsAtTheEnds) {
  const Trajectory tr = Tumbling(3);
  const Trajectory later = ShiftedBySamples(tr, 1);
  const Trajectory earlier = ShiftedBySamples(tr, -1);
  // later: q1, q2, q2; earlier: q0, q0, q1; timestamps unchanged.
  const int later_src[3] = {1, 2, 2}, earlier_src[3] = {0, 0, 1};
  for (int k = 0; k < 3; ++k) {
    EXPECT_TRUE(later.q_wxyz.row(k) == tr.q_wxyz.row(later_src[k])) << k;
    EXPECT_TRUE(earlier.q_wxyz.row(k) == tr.q_wxyz.row(earlier_src[k])) << k;
    EXPECT_EQ(later.t[k], tr.t[k]);
  }
}

TEST(BroadDiagnosticsTest, ReadLaterInterpolatesAConstantRate) {
  // q(t) = Exp(ω t z) at 100 Hz: read 4 ms later, sample k is Exp(ω (t_k + 0.004) z).
  const double w = 2.0;  // rad/s
  Trajectory tr;
  const int n = 11;
  tr.t.resize(n);
  tr.q_wxyz.resize(n, 4);
  tr.gyr_bias = MatX3::Zero(n, 3);
  for (int k = 0; k < n; ++k) {
    tr.t[k] = 0.01 * k;
    tr.set_q(k, QuatExp(Vec3(0, 0, w * tr.t[k])));
  }
  const Trajectory later = ReadLater(tr, 0.004);
  for (int k = 0; k + 1 < n; ++k) {
    EXPECT_NEAR(AngleDeg(later.q(k), QuatExp(Vec3(0, 0, w * (tr.t[k] + 0.004)))), 0.0, 1e-9);
    EXPECT_EQ(later.t[k], tr.t[k]);
  }
  EXPECT_TRUE(later.q_wxyz.row(n - 1).hasNaN());  // beyond the end
}

TEST(BroadDiagnosticsTest, TiltByTimeScaleSeparatesAnOffsetFromAFastWobble) {
  // est = Exp(e) ⊗ ref with e = (a + b sin(2π f t), 0, 0) about east, a = 0.2°, b = 0.1°,
  // f = 5 Hz at 100 Hz over 20 s: the 1 s mean holds a whole number of periods, so the slow
  // part is a (RMS a), the fast part the sine (RMS b/√2), the whole √(a² + b²/2). A heading
  // error (about up) must not count. The masked-out first second carries a gross tilt.
  const Trajectory ref = Tumbling(2001);
  Trajectory est = ref;
  VecX mask = VecX::Ones(ref.size());
  const double a = 0.2 * kDegToRad, b = 0.1 * kDegToRad;
  for (int k = 0; k < ref.size(); ++k) {
    const double t = ref.t[k];
    const double tilt = k < 100 ? 0.5 : a + b * std::sin(2.0 * kPi * 5.0 * t);
    if (k < 100) mask[k] = 0.0;
    est.set_q(k, QuatExp(Vec3(tilt, 0.0, 0.03)) * ref.q(k));
  }
  const TiltScales s = TiltByTimeScale(est, ref, mask, 1.0);
  EXPECT_EQ(s.samples, 1901);
  // The rotation vector (tilt, 0, 0.03) has east component ≈ tilt (the up part couples at
  // second order: |2 vec| = 2 sin(θ/2), 1e-4 relative here); the window's edges near the
  // masked stretch see part of a period, hence the tolerance.
  EXPECT_NEAR(s.slow_deg, 0.2, 0.003);
  EXPECT_NEAR(s.fast_deg, 0.1 / std::sqrt(2.0), 0.003);
  EXPECT_NEAR(s.all_deg, std::sqrt(0.2 * 0.2 + 0.1 * 0.1 / 2.0), 0.001);
}

TEST(BroadDiagnosticsTest, ReferenceGyroDisagreementSeesJitterAndTheSensorRotation) {
  // A gyro log at 100 Hz and the orientation it integrates to (q_k after gyro sample k): a
  // reference equal to it disagrees by rounding only. White body-frame jitter Exp(n_k),
  // n_k ~ N(0, σ² I) per axis, gives ref_k* ref_{k+m} ≈ Exp(−n_k) (q_k* q_{k+m}) Exp(n_{k+m}):
  // an RMS angle of σ √6 for every m. A reference in axes turned by δ (ref = q ⊗ Exp(δ))
  // agrees again once δ is passed.
  const int n = 4000;
  ImuLog imu;
  imu.t.resize(n);
  imu.gyr.resize(n, 3);
  Trajectory ref;
  ref.t.resize(n);
  ref.q_wxyz.resize(n, 4);
  ref.gyr_bias = MatX3::Zero(n, 3);
  Quat q = Quat::Identity();
  for (int k = 0; k < n; ++k) {
    const double t = 0.01 * k;
    imu.t[k] = ref.t[k] = t;
    imu.gyr.row(k) << 1.5 * std::sin(0.9 * t), 0.8 * std::cos(1.7 * t), 2.0;
    if (k > 0) q = IntegrateGyroStep(q, imu.gyr.row(k).transpose(), 0.01);
    ref.set_q(k, q);
  }
  const VecX mask = VecX::Ones(n);
  const MatX3 no_bias;
  for (int m : {1, 10, 100}) {
    EXPECT_LT(ReferenceGyroDisagreement(imu, ref, mask, no_bias, Vec3::Zero(), m), 1e-9) << m;
  }
  // A constant bias b in the log, removed through the bias argument.
  ImuLog biased = imu;
  const Vec3 b(0.01, -0.02, 0.005);
  for (int k = 0; k < n; ++k) biased.gyr.row(k) += b.transpose();
  const MatX3 bias = b.transpose().replicate(n, 1);
  EXPECT_LT(ReferenceGyroDisagreement(biased, ref, mask, bias, Vec3::Zero(), 100), 1e-9);
  EXPECT_GT(ReferenceGyroDisagreement(biased, ref, mask, no_bias, Vec3::Zero(), 100), 1.0);

  const Vec3 delta(0.02, -0.01, 0.03);  // rad
  Trajectory turned = ref, jittered = ref;
  std::mt19937 rng(7);
  const double sigma = 0.1 * kDegToRad;
  std::normal_distribution<double> noise(0.0, sigma);
  for (int k = 0; k < n; ++k) {
    turned.set_q(k, ref.q(k) * QuatExp(delta));
    jittered.set_q(k, ref.q(k) * QuatExp(Vec3(noise(rng), noise(rng), noise(rng))));
  }
  EXPECT_GT(ReferenceGyroDisagreement(imu, turned, mask, no_bias, Vec3::Zero(), 100), 0.5);
  EXPECT_LT(ReferenceGyroDisagreement(imu, turned, mask, no_bias, delta, 100), 1e-9);
  const double expected = 0.1 * std::sqrt(6.0);  // deg
  for (int m : {1, 10, 100}) {
    EXPECT_NEAR(ReferenceGyroDisagreement(imu, jittered, mask, no_bias, Vec3::Zero(), m), expected,
                0.03 * expected)
        << m;
  }
}

TEST(BroadDiagnosticsTest, MisalignmentFitRecoversEarthAndSensorRotations) {
  const Trajectory est = Tumbling(2000);
  const Vec3 eps(0.010, -0.020, 0.015), delta(-0.030, 0.005, 0.020);  // rad
  Trajectory ref = est;
  for (int k = 0; k < ref.size(); ++k) ref.set_q(k, QuatExp(eps) * est.q(k) * QuatExp(delta));
  // Samples outside the mask carry a gross error that must not enter the fit.
  VecX mask = VecX::Ones(est.size());
  for (int k = 0; k < 100; ++k) {
    mask[k] = 0.0;
    ref.set_q(k, QuatExp(Vec3(1.0, 0, 0)) * ref.q(k));
  }
  const calib::ConstantRotations m = calib::FitConstantRotations(est, ref, mask);
  EXPECT_LT((m.earth_rotvec - eps).norm(), 1e-9);
  EXPECT_LT((m.sensor_rotvec - delta).norm(), 1e-9);
  for (int k = 100; k < est.size(); k += 97) {
    EXPECT_NEAR(AngleDeg(m.corrected.q(k), ref.q(k)), 0.0, 1e-7) << k;
  }
}

TEST(BroadDiagnosticsTest, MisalignmentFitOfAnAlignedEstimateIsZero) {
  const Trajectory est = Tumbling(500);
  const calib::ConstantRotations m = calib::FitConstantRotations(est, est, VecX::Ones(est.size()));
  EXPECT_LT(m.earth_rotvec.norm(), 1e-12);
  EXPECT_LT(m.sensor_rotvec.norm(), 1e-12);
}

TEST(BroadDiagnosticsTest, HardIronFitToReferenceRecoversAnAddedOffset) {
  // The calibration routine's log, corrected with the simulator's true calibration, then offset
  // by a known hard iron b; the reference is the true orientation.
  const sim::SimOutput out = sim::RunScenario(sim::Scenario::kCalibration, 5);
  io::BroadTrial trial;
  trial.name = "simulated calibration";
  trial.imu = out.true_calibration.Apply(out.imu);
  trial.reference = out.truth;
  const int n = trial.imu.size();
  double F = 0.0;
  for (int k = 0; k < n; ++k) F += trial.imu.mag.row(k).norm() / n;
  const Vec3 b = Vec3(0.05, -0.03, 0.04) * F;
  trial.imu.mag.rowwise() += b.transpose();
  // Excluded samples carry a gross extra offset that must not enter the fit.
  VecX exclude = VecX::Zero(n);
  for (int k = 0; k < n / 4; ++k) {
    exclude[k] = 1.0;
    trial.imu.mag.row(k) += Vec3(0.5 * F, 0, 0).transpose();
  }
  const calib::OrientedHardIronFit fit = FitHardIronToReference(trial, 0.0, exclude);
  ASSERT_TRUE(fit.ok);
  EXPECT_EQ(fit.used, n - n / 4);
  // Sensor noise only: the residual is noise-sized and b is recovered to 0.2 % of F.
  EXPECT_LT((fit.hard_iron - b).norm(), 0.002 * F) << fit.hard_iron.transpose();
  EXPECT_LT(fit.rms_residual, 0.02 * F);
}

TEST(BroadReferenceTest, VqfMeanIsTheReadmeRowForAllTrialsElseTheMeanOfRows) {
  std::vector<std::string> all;
  for (const auto& [name, unused] : OfflineVqfFigures()) all.push_back(name);
  ASSERT_EQ(all.size(), 14u);
  const VqfFigures readme = OfflineVqfMeanOver(all);
  EXPECT_DOUBLE_EQ(readme.total, 1.70);
  EXPECT_DOUBLE_EQ(readme.heading, 1.57);
  EXPECT_DOUBLE_EQ(readme.inclination, 0.50);
  // Two trials (and an unknown one, skipped): the mean of their rows.
  const VqfFigures two = OfflineVqfMeanOver(
      {"02_undisturbed_slow_rotation_B", "07_undisturbed_fast_rotation_B", "unknown"});
  EXPECT_DOUBLE_EQ(two.total, (1.01 + 1.71) / 2);
  EXPECT_DOUBLE_EQ(two.heading, (0.97 + 1.42) / 2);
  EXPECT_DOUBLE_EQ(two.inclination, (0.31 + 0.96) / 2);
  EXPECT_TRUE(std::isnan(OfflineVqfMeanOver({"unknown"}).total));
}

/// The line of `text` that starts with `label` (after table padding), or "".
std::string RowOf(const std::string& text, const std::string& label) {
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(start, end - start);
    const size_t first = line.find_first_not_of(" |");
    if (first != std::string::npos && line.compare(first, label.size(), label) == 0) return line;
    start = end + 1;
  }
  return "";
}

TEST(BroadDiagnosticsTest, FormatShowsTheMeansOfTheRows) {
  BroadDiagnosticsRow a, b;
  a.trial = "t1";
  b.trial = "t2";
  a.as_given.total_deg = 1.2;
  b.as_given.total_deg = 1.6;
  a.diagnostics.early.total_deg = 0.25;
  b.diagnostics.early.total_deg = 0.75;
  a.diagnostics.rest_error_deg = Vec3(3.0, 0.0, 0.0);
  a.diagnostics.rest_samples = 10;  // b has no rest samples: the rest mean is a's alone
  b.diagnostics.rest_error_deg = Vec3(7.0, 0.0, 0.0);
  const std::string s = FormatBroadDiagnostics({a, b});
  const size_t lag = s.find("IMU lag diagnostic"), rest = s.find("Initial-rest diagnostic");
  ASSERT_NE(lag, std::string::npos);
  ASSERT_NE(rest, std::string::npos);
  // Timing mean: early (0.25 + 0.75) / 2 = 0.50, as given (1.2 + 1.6) / 2 = 1.40.
  const std::string timing_mean = RowOf(s.substr(0, lag), "mean");
  EXPECT_NE(timing_mean.find("0.50"), std::string::npos) << timing_mean;
  EXPECT_NE(timing_mean.find("1.40"), std::string::npos) << timing_mean;
  // No lag estimated: the lag rows are dashes and that table has no mean row.
  EXPECT_EQ(RowOf(s.substr(lag, rest - lag), "mean"), "");
  EXPECT_NE(RowOf(s.substr(lag, rest - lag), "t1").find("-"), std::string::npos);
  // Rest mean over the trials with rest samples only: 3.00, not (3 + 7) / 2.
  const std::string rest_mean = RowOf(s.substr(rest), "mean");
  EXPECT_NE(rest_mean.find("3.00"), std::string::npos) << rest_mean;
  EXPECT_EQ(rest_mean.find("5.00"), std::string::npos) << rest_mean;
}

}  // namespace
}  // namespace mimu::eval
