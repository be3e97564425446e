#include "eval/metrics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"

namespace mimu::eval {
namespace {

constexpr double kTol = 1e-9;  // degrees

Quat Rz(double deg) { return Quat(Eigen::AngleAxisd(deg * kDegToRad, Vec3::UnitZ())); }
Quat Rx(double deg) { return Quat(Eigen::AngleAxisd(deg * kDegToRad, Vec3::UnitX())); }

/// A reference with a non-trivial attitude at each sample, 100 Hz.
Trajectory Reference(int n) {
  Trajectory ref;
  ref.Resize(n);
  for (int k = 0; k < n; ++k) {
    ref.t[k] = 0.01 * k;
    ref.set_q(k, QuatFromEulerZyx(0.2 + 0.01 * k, -0.3, 1.0 + 0.02 * k));
  }
  return ref;
}

/// estimate_k = delta_k ⊗ reference_k: an earth-frame error delta_k.
Trajectory Perturbed(const Trajectory& ref, const std::vector<Quat>& delta) {
  Trajectory est = ref;
  for (int k = 0; k < ref.size(); ++k) est.set_q(k, (delta[k] * ref.q(k)).normalized());
  return est;
}

TEST(ErrorAnglesTest, HeadingOnlyAndInclinationOnly) {
  const Quat q_ref = QuatFromEulerZyx(0.3, -0.2, 2.0);
  const QuatErrorAngles h = ErrorAngles(Rz(10) * q_ref, q_ref);
  EXPECT_NEAR(h.total * kRadToDeg, 10.0, kTol);
  EXPECT_NEAR(h.heading * kRadToDeg, 10.0, kTol);
  EXPECT_NEAR(h.inclination * kRadToDeg, 0.0, kTol);
  EXPECT_NEAR(h.heading_signed * kRadToDeg, 10.0, kTol);
  EXPECT_NEAR(ErrorAngles(Rz(-10) * q_ref, q_ref).heading_signed * kRadToDeg, -10.0, kTol);
  const QuatErrorAngles i = ErrorAngles(Rx(5) * q_ref, q_ref);
  EXPECT_NEAR(i.total * kRadToDeg, 5.0, kTol);
  EXPECT_NEAR(i.heading * kRadToDeg, 0.0, kTol);
  EXPECT_NEAR(i.inclination * kRadToDeg, 5.0, kTol);
  // −q is the same rotation.
  const Quat neg(-q_ref.w(), -q_ref.x(), -q_ref.y(), -q_ref.z());
  EXPECT_NEAR(ErrorAngles(Rx(5) * q_ref, neg).total * kRadToDeg, 5.0, kTol);
}

TEST(ErrorAnglesTest, CombinedHeadingAndTilt) {
  // q_err = Rz(a) ⊗ Rx(b) = [cos(a/2)cos(b/2), cos(a/2)sin(b/2), sin(a/2)sin(b/2),
  // sin(a/2)cos(b/2)]: w² + z² = cos²(b/2) -> inclination b; z/w = tan(a/2) -> heading a;
  // |w| = cos(a/2)cos(b/2) -> total 2·acos(cos(a/2)cos(b/2)).
  const double a = 10.0, b = 5.0;
  const QuatErrorAngles e = ErrorAngles(Rz(a) * Rx(b), Quat::Identity());
  EXPECT_NEAR(e.heading * kRadToDeg, a, kTol);
  EXPECT_NEAR(e.inclination * kRadToDeg, b, kTol);
  const double total = 2.0 * std::acos(std::cos(a / 2 * kDegToRad) * std::cos(b / 2 * kDegToRad));
  EXPECT_NEAR(e.total, total, 1e-12);
}

TEST(ErrorAnglesTest, ErrorIsInTheEarthFrame) {
  // The sensor is rolled 90° (Rx(90°) maps sensor z to earth −y). A 10° error about the sensor
  // z axis, q_est = q_ref ⊗ Rz(10°), is a rotation about the horizontal earth axis −y: pure
  // inclination, no heading.
  const Quat q_ref = Rx(90);
  const QuatErrorAngles e = ErrorAngles(q_ref * Rz(10), q_ref);
  EXPECT_NEAR(e.inclination * kRadToDeg, 10.0, kTol);
  EXPECT_NEAR(e.heading * kRadToDeg, 0.0, kTol);
}

TEST(ErrorAnglesTest, ExactNearZero) {
  // 1e-7 rad: 2·acos|w| in double precision would give ≈ 0 or ≈ 2e-8 noise; atan2 keeps it.
  const Quat q_ref = QuatFromEulerZyx(0.1, 0.2, 0.3);
  const QuatErrorAngles e = ErrorAngles(QuatExp(Vec3(0, 0, 1e-7)) * q_ref, q_ref);
  EXPECT_NEAR(e.total, 1e-7, 1e-15);
  EXPECT_EQ(ErrorAngles(q_ref, q_ref).total, 0.0);
}

// q and −q are one rotation: the error angles, and so every RMSE, must not see the sign of
// either quaternion, including errors near 180° (where 2·acos|w| has its kink).
TEST(ErrorAnglesTest, SignOfEitherQuaternionDoesNotMatter) {
  auto neg = [](const Quat& q) { return Quat(-q.w(), -q.x(), -q.y(), -q.z()); };
  const Quat ref = QuatFromEulerZyx(0.3, -0.2, 2.9);
  for (const double deg : {0.001, 30.0, 179.0, 179.999}) {
    const Quat est =
        Quat(Eigen::AngleAxisd(deg * kDegToRad, Vec3(0.3, -1.0, 0.5).normalized())) * ref;
    const QuatErrorAngles e = ErrorAngles(est, ref);
    EXPECT_NEAR(e.total, deg * kDegToRad, 1e-9) << deg;
    for (const QuatErrorAngles& f : {ErrorAngles(neg(est), ref), ErrorAngles(est, neg(ref)),
                                     ErrorAngles(neg(est), neg(ref))}) {
      EXPECT_NEAR(f.total, e.total, 1e-12) << deg;
      EXPECT_NEAR(f.heading, e.heading, 1e-12) << deg;
      EXPECT_NEAR(f.inclination, e.inclination, 1e-12) << deg;
      EXPECT_NEAR(f.heading_signed, e.heading_signed, 1e-12) << deg;
    }
  }
  // A trajectory whose samples alternate in sign scores as the same trajectory.
  Trajectory ref_t, est_t;
  ref_t.Resize(6);
  est_t.Resize(6);
  for (int k = 0; k < 6; ++k) {
    ref_t.t[k] = est_t.t[k] = 0.01 * k;
    const Quat r = QuatFromEulerZyx(0.1 * k, -0.05 * k, 0.7 * k);
    const Quat q = QuatFromYaw(0.02 * (k + 1)) * r;
    ref_t.set_q(k, r);
    est_t.set_q(k, k % 2 ? neg(q) : q);
  }
  Trajectory est_same = est_t;
  for (int k = 0; k < 6; ++k) est_same.set_q(k, k % 2 ? neg(est_t.q(k)) : est_t.q(k));
  const OrientationMetrics a = ScoreOrientation(est_t, ref_t);
  const OrientationMetrics b = ScoreOrientation(est_same, ref_t);
  EXPECT_NEAR(a.all.total_deg, b.all.total_deg, 1e-12);
  EXPECT_NEAR(a.all.yaw_deg, b.all.yaw_deg, 1e-12);
  EXPECT_NEAR(a.all.heading_deg, b.all.heading_deg, 1e-12);
  EXPECT_GT(a.all.total_deg, 0.5);
}

TEST(ScoreTest, RmseOfKnownHeadingErrors) {
  // Heading errors 1, 2, 3, 4°: RMSE = sqrt((1 + 4 + 9 + 16) / 4) = sqrt(7.5)°. A left Rz only
  // changes yaw in ZYX (Rz(θ) Rz(ψ) Ry Rx), so roll/pitch errors are 0 and yaw RMSE = sqrt(7.5).
  const Trajectory ref = Reference(4);
  const Trajectory est = Perturbed(ref, {Rz(1), Rz(2), Rz(3), Rz(4)});
  const OrientationMetrics m = ScoreOrientation(est, ref);
  EXPECT_NEAR(m.all.total_deg, std::sqrt(7.5), kTol);
  EXPECT_NEAR(m.all.heading_deg, std::sqrt(7.5), kTol);
  EXPECT_NEAR(m.all.inclination_deg, 0.0, kTol);
  EXPECT_NEAR(m.all.yaw_deg, std::sqrt(7.5), kTol);
  EXPECT_NEAR(m.all.roll_deg, 0.0, kTol);
  EXPECT_NEAR(m.all.pitch_deg, 0.0, kTol);
  EXPECT_EQ(m.all.samples, 4);
  EXPECT_EQ(m.samples_in_mask, 4);
}

TEST(ScoreTest, MaskAndNanReferenceRowsAreSkippedAndCounted) {
  const Trajectory ref0 = Reference(6);
  Trajectory est = Perturbed(ref0, {Rx(3), Rx(3), Rx(100), Rx(3), Rx(7), Rx(3)});
  Trajectory ref = ref0;
  ref.q_wxyz.row(4).setConstant(std::nan(""));  // 7° sample has no reference
  VecX mask(6);
  mask << 1, 1, 0, 1, 1, 1;  // 100° sample is outside the movement phase
  const OrientationMetrics m = ScoreOrientation(est, ref, mask, MatX3(0, 3));
  EXPECT_EQ(m.samples_in_mask, 5);
  EXPECT_EQ(m.reference_nan_skipped, 1);
  EXPECT_EQ(m.all.samples, 4);
  EXPECT_NEAR(m.all.inclination_deg, 3.0, kTol);
  EXPECT_NEAR(m.all.total_deg, 3.0, kTol);
  // A NaN estimate row is counted separately.
  est.q_wxyz.row(1).setConstant(std::nan(""));
  const OrientationMetrics m2 = ScoreOrientation(est, ref, mask, MatX3(0, 3));
  EXPECT_EQ(m2.estimate_nan_skipped, 1);
  EXPECT_EQ(m2.all.samples, 3);
}

TEST(ScoreTest, StaticDynamicSplitUsesTheGivenAngularVelocity) {
  // Samples 0, 2 at 10°/s (static), 1, 3 at 30°/s (dynamic); errors 1° static, 4° dynamic.
  const Trajectory ref = Reference(4);
  const Trajectory est = Perturbed(ref, {Rz(1), Rz(4), Rz(-1), Rz(4)});
  MatX3 omega(4, 3);
  omega << 0, 0, 10, 0, 30, 0, 10, 0, 0, 0, 0, -30;
  omega *= kDegToRad;
  const OrientationMetrics m = ScoreOrientation(est, ref, VecX(), omega);
  EXPECT_EQ(m.static_.samples, 2);
  EXPECT_EQ(m.dynamic.samples, 2);
  EXPECT_NEAR(m.static_.heading_deg, 1.0, kTol);
  EXPECT_NEAR(m.dynamic.heading_deg, 4.0, kTol);
  EXPECT_NEAR(m.static_.yaw_deg, 1.0, kTol);
  EXPECT_NEAR(m.all.heading_deg, std::sqrt((1 + 16 + 1 + 16) / 4.0), kTol);
  // Exactly 20°/s counts as dynamic (paper: static < 20°/s, dynamic ≥ 20°/s).
  omega.setZero();
  omega(0, 0) = 20.0 * kDegToRad;
  const OrientationMetrics m2 = ScoreOrientation(est, ref, VecX(), omega);
  EXPECT_EQ(m2.dynamic.samples, 1);
  EXPECT_EQ(m2.static_.samples, 3);
}

TEST(ScoreTest, StaticDynamicSplitFromReferenceRotation) {
  // Reference rotating about z at 10°/s for 50 samples then at 40°/s: ω from the reference.
  Trajectory ref;
  ref.Resize(100);
  double yaw = 0.0;
  for (int k = 0; k < 100; ++k) {
    ref.t[k] = 0.01 * k;
    if (k > 0) yaw += (k < 50 ? 10.0 : 40.0) * kDegToRad * 0.01;
    ref.set_q(k, QuatFromYaw(yaw));
  }
  const Trajectory est = Perturbed(ref, std::vector<Quat>(100, Rx(2)));
  const OrientationMetrics m = ScoreOrientation(est, ref);
  EXPECT_EQ(m.static_.samples, 50);  // row 0 repeats ω_1 = 10°/s
  EXPECT_EQ(m.dynamic.samples, 50);
  EXPECT_NEAR(m.dynamic.inclination_deg, 2.0, kTol);
}

TEST(ScoreTest, EulerDifferencesAreWrapped) {
  Trajectory ref;
  ref.Resize(1);
  ref.set_q(0, QuatFromEulerZyx(0.0, 0.0, -179.0 * kDegToRad));
  Trajectory est = ref;
  est.set_q(0, QuatFromEulerZyx(0.0, 0.0, 179.0 * kDegToRad));
  const OrientationMetrics m = ScoreOrientation(est, ref);
  EXPECT_NEAR(m.all.yaw_deg, 2.0, kTol);  // not 358°
  EXPECT_NEAR(m.all.heading_deg, 2.0, kTol);
}

TEST(ScoreTest, RemovesConstantHeadingOffset) {
  // est = Rz(30°) ⊗ Rx(±2°) ⊗ ref: q_err = Rz(30°) Rx(±2°) has heading 30° exactly (see
  // CombinedHeadingAndTilt), so the offset is 30° and what remains is 2° inclination.
  const int n = 10;
  const Trajectory ref = Reference(n);
  std::vector<Quat> delta;
  for (int k = 0; k < n; ++k) delta.push_back(Rz(30) * Rx(k % 2 ? 2 : -2));
  const Trajectory est = Perturbed(ref, delta);
  ScoreOptions opt;
  opt.remove_heading_offset = true;
  const OrientationMetrics m = ScoreOrientation(est, ref, opt);
  EXPECT_TRUE(m.heading_offset_removed);
  EXPECT_NEAR(m.heading_offset_deg, 30.0, kTol);
  EXPECT_NEAR(m.all.heading_deg, 0.0, kTol);
  EXPECT_NEAR(m.all.inclination_deg, 2.0, kTol);
  EXPECT_NEAR(m.all.total_deg, 2.0, kTol);
  const OrientationMetrics raw = ScoreOrientation(est, ref);
  EXPECT_FALSE(raw.heading_offset_removed);
  EXPECT_NEAR(raw.all.heading_deg, 30.0, kTol);
}

TEST(ScoreTest, HeadingOffsetIsACircularMeanAcross180) {
  // Offsets 177° and 181° (= −179°): the circular mean is 179°; an arithmetic mean of the
  // wrapped values would give −1°. After removal each sample is 2° off in heading.
  const Trajectory ref = Reference(2);
  const Trajectory est = Perturbed(ref, {Rz(177), Rz(181)});
  ScoreOptions opt;
  opt.remove_heading_offset = true;
  const OrientationMetrics m = ScoreOrientation(est, ref, opt);
  EXPECT_NEAR(m.heading_offset_deg, 179.0, kTol);
  EXPECT_NEAR(m.all.heading_deg, 2.0, kTol);
}

TEST(ScoreTest, SizeMismatchIsAnError) {
  EXPECT_THROW(ScoreOrientation(Reference(3), Reference(4)), Error);
  EXPECT_THROW(ScoreOrientation(Reference(3), Reference(3), VecX::Ones(2), MatX3(0, 3)), Error);
}

TEST(ScoreTest, JsonHasTheDocumentedKeysAndNullForEmptySets) {
  const Trajectory ref = Reference(3);
  const Trajectory est = Perturbed(ref, {Rz(3), Rz(3), Rz(3)});
  MatX3 omega = MatX3::Zero(3, 3);  // all static: the dynamic set is empty
  const nlohmann::json j = ScoreOrientation(est, ref, VecX(), omega).ToJson();
  for (const char* key :
       {"total_rmse_deg", "heading_rmse_deg", "inclination_rmse_deg", "roll_rmse_deg",
        "pitch_rmse_deg", "yaw_rmse_deg", "roll_rmse_static_deg", "total_rmse_dynamic_deg",
        "samples", "samples_static", "samples_dynamic", "reference_nan_skipped"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_NEAR(j["heading_rmse_deg"].get<double>(), 3.0, kTol);
  EXPECT_NEAR(j["yaw_rmse_static_deg"].get<double>(), 3.0, kTol);
  EXPECT_TRUE(j["total_rmse_dynamic_deg"].is_null());
  EXPECT_EQ(j["samples_dynamic"].get<int>(), 0);
}

TEST(MeanOfTrialsTest, AveragesFiniteRmses) {
  OrientationMetrics a, b;
  a.all.total_deg = 1.0;
  b.all.total_deg = 3.0;
  a.dynamic.total_deg = std::nan("");
  b.dynamic.total_deg = 5.0;
  a.all.samples = 10;
  b.all.samples = 20;
  const OrientationMetrics m = MeanOfTrials({a, b});
  EXPECT_EQ(m.all.total_deg, 2.0);
  EXPECT_EQ(m.dynamic.total_deg, 5.0);
  EXPECT_EQ(m.all.samples, 30);
}

TEST(MaxEulerDeviationTest, HandComputedWindow) {
  // Yaw 0, 1, −3, 2, 50° at t = 0..4 s, roll 0, 0, 0.5, −1, 0°; window [1, 3] starts at t = 1
  // (yaw 1°): yaw deviations 0, −4, 1 -> 4°; roll 0, 0.5, −1 -> 1°; t = 4 is outside.
  Trajectory traj;
  traj.Resize(5);
  const double yaw[5] = {0, 1, -3, 2, 50};
  const double roll[5] = {0, 0, 0.5, -1, 0};
  for (int k = 0; k < 5; ++k) {
    traj.t[k] = k;
    traj.set_q(k, QuatFromEulerZyx(roll[k] * kDegToRad, 0.0, yaw[k] * kDegToRad));
  }
  const EulerDeviation d = MaxEulerDeviation(traj, 1.0, 3.0);
  EXPECT_EQ(d.samples, 3);
  EXPECT_EQ(d.t_initial, 1.0);
  EXPECT_NEAR(d.initial_deg[2], 1.0, kTol);
  EXPECT_NEAR(d.max_abs_deg[0], 1.0, kTol);
  EXPECT_NEAR(d.max_abs_deg[1], 0.0, kTol);
  EXPECT_NEAR(d.max_abs_deg[2], 4.0, kTol);
  EXPECT_THROW(MaxEulerDeviation(traj, 10.0, 11.0), Error);
}

TEST(MaxEulerDeviationTest, WrapsAcross180) {
  Trajectory traj;
  traj.Resize(2);
  traj.t << 0.0, 1.0;
  traj.set_q(0, QuatFromYaw(179.0 * kDegToRad));
  traj.set_q(1, QuatFromYaw(-178.0 * kDegToRad));
  EXPECT_NEAR(MaxEulerDeviation(traj, 0.0, 1.0).max_abs_deg[2], 3.0, kTol);
}

}  // namespace
}  // namespace mimu::eval
