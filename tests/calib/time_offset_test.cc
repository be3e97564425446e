// IMU <-> reference time offset (calib/time_offset.h, the alignment's body/time fit against a
// reference on the IMU's timestamps) on hand-made logs: a smooth rotation whose
// gyro is generated exactly, in the toolkit's sequence convention, from the motion delayed by a
// known offset, and the reference from the undelayed motion.
#include "calib/time_offset.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/conventions.h"
#include "tests/core/expect_error.h"

namespace mimu::calib {
namespace {

constexpr double kRate = 285.7;  // BROAD's sampling rate, Hz
constexpr double kDt = 1.0 / kRate;

/// A smooth 3-axis motion, |ω| up to about 6 rad/s.
Quat Motion(double t) {
  const Vec3 r(0.8 * std::sin(2 * kPi * 0.7 * t), 0.6 * std::sin(2 * kPi * 1.1 * t + 1.0),
               1.2 * std::sin(2 * kPi * 0.4 * t + 2.0));
  return QuatExp(r);
}

struct Pair {
  ImuLog imu;
  Trajectory ref;
};

/// `seconds` of motion; the IMU lags the reference by offset_s: gyro sample k is the rate of
/// the motion over (t_{k-1} − offset, t_k − offset], the reference is the motion at t_k.
Pair MakePair(double offset_s, double seconds = 20.0, double gyr_noise = 0.0, double gyr_bias = 0.0,
              double ref_noise_rad = 0.0, uint32_t seed = 1) {
  const int n = static_cast<int>(seconds * kRate);
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  Pair p;
  p.imu.t.resize(n);
  p.imu.gyr.resize(n, 3);
  p.imu.acc = MatX3::Zero(n, 3);
  p.ref.Resize(n);
  for (int k = 0; k < n; ++k) {
    const double t = k * kDt;
    p.imu.t[k] = t;
    p.ref.t[k] = t;
    const Quat q0 = Motion(t - kDt - offset_s), q1 = Motion(t - offset_s);
    Vec3 w = QuatLog(q0.conjugate() * q1) / kDt;
    for (int a = 0; a < 3; ++a) w[a] += gyr_bias + gyr_noise * gauss(rng);
    p.imu.gyr.row(k) = w.transpose();
    const Vec3 e(gauss(rng), gauss(rng), gauss(rng));
    p.ref.set_q(k, Motion(t) * QuatExp(ref_noise_rad * e));
  }
  return p;
}

TEST(TimeOffsetTest, RecoversKnownOffsetsOfWholeAndFractionalSamples) {
  // Off the 0.05-sample grid, so that the parabola's refinement is what is tested.
  for (double samples : {0.0, 0.63, -1.337, 4.2718}) {
    const Pair p = MakePair(samples * kDt);
    const TimeOffsetEstimate e = EstimateTimeOffset(p.imu, p.ref);
    ASSERT_TRUE(e.estimated) << samples;
    // Exact data: the gyro's window means are exact, the reference's are central orientation
    // differences, whose second-order error on this motion limits the estimate (≤ 0.005
    // samples, 17 µs).
    EXPECT_NEAR(e.offset_samples, samples, 0.005) << samples;
    EXPECT_NEAR(e.offset_s, e.offset_samples * kDt, 1e-9);
    EXPECT_GT(e.samples, 1000);
    // The reference's frame is the IMU's and the gyro has no bias.
    EXPECT_LT(2.0 * std::asin(std::min(1.0, e.body.q_imu_marker.vec().norm())) * kRadToDeg, 0.01);
    EXPECT_LT(e.body.gyro_bias_rad_s.norm(), 1e-3);
    EXPECT_LE(e.body.residual_rms_rad_s, e.body.residual_rms_initial_rad_s + 1e-9);
  }
}

TEST(TimeOffsetTest, ToleratesSensorNoiseBiasAndNoisyReference) {
  // MEMS-class gyro noise (0.01 rad/s per sample), a 0.02 rad/s bias and a reference jittered
  // by 0.1° per sample (optical noise after fitting a rigid body).
  const Pair p = MakePair(0.7 * kDt, 30.0, 0.01, 0.02, 0.1 * kDegToRad, 7);
  const TimeOffsetEstimate e = EstimateTimeOffset(p.imu, p.ref);
  ASSERT_TRUE(e.estimated);
  EXPECT_NEAR(e.offset_samples, 0.7, 0.1);
}

TEST(TimeOffsetTest, SkipsReferenceGaps) {
  Pair p = MakePair(0.7 * kDt);
  for (int k = 1000; k < 1600; ++k) p.ref.q_wxyz.row(k).setConstant(std::nan(""));
  const TimeOffsetEstimate e = EstimateTimeOffset(p.imu, p.ref);
  ASSERT_TRUE(e.estimated);
  EXPECT_NEAR(e.offset_samples, 0.7, 0.03);
  EXPECT_LT(e.samples, p.imu.size() - 600);
}

TEST(TimeOffsetTest, NoEstimateWithoutRotationOrOutsideTheRange) {
  Pair still = MakePair(0.0);
  for (int k = 0; k < still.imu.size(); ++k) {
    still.ref.set_q(k, Quat::Identity());
    still.imu.gyr.row(k).setZero();
  }
  const TimeOffsetEstimate e0 = EstimateTimeOffset(still.imu, still.ref);
  EXPECT_FALSE(e0.estimated);
  EXPECT_EQ(e0.samples, 0);
  EXPECT_FALSE(e0.why.empty());

  // 0.4 s is found within the default ±1 s; a range of ±0.1 s around 0 cannot see it, and
  // what it finds there does not correlate (the refusal says so).
  const Pair far = MakePair(0.4);
  const TimeOffsetEstimate e1 = EstimateTimeOffset(far.imu, far.ref);
  ASSERT_TRUE(e1.estimated) << e1.why;
  EXPECT_NEAR(e1.offset_s, 0.4, 0.03 * kDt);
  BodyAlignmentParams narrow = ReferenceLagParams();
  narrow.max_offset_s = 0.1;
  narrow.min_correlation = 0.9;
  const TimeOffsetEstimate e2 = EstimateTimeOffset(far.imu, far.ref, VecX(), narrow);
  EXPECT_FALSE(e2.estimated) << e2.offset_s;
  EXPECT_NE(e2.why.find("do not match"), std::string::npos) << e2.why;
}

TEST(TimeOffsetTest, MaskLimitsTheSamples) {
  const Pair p = MakePair(0.7 * kDt);
  const int n = p.imu.size();
  VecX none = VecX::Zero(n);
  EXPECT_FALSE(EstimateTimeOffset(p.imu, p.ref, none).estimated);
  VecX half = VecX::Zero(n);
  half.head(n / 2).setOnes();
  const TimeOffsetEstimate all = EstimateTimeOffset(p.imu, p.ref);
  const TimeOffsetEstimate e = EstimateTimeOffset(p.imu, p.ref, half);
  ASSERT_TRUE(e.estimated);
  EXPECT_LT(e.samples, 0.6 * all.samples);
  EXPECT_NEAR(e.offset_samples, 0.7, 0.03);
}

TEST(TimeOffsetTest, RejectsMismatchedInputs) {
  Pair p = MakePair(0.0, 2.0);
  Trajectory shorter = p.ref;
  shorter.t = p.ref.t.head(p.imu.size() - 1);
  shorter.q_wxyz = p.ref.q_wxyz.topRows(p.imu.size() - 1);
  testing::ExpectErrorContains([&] { EstimateTimeOffset(p.imu, shorter); },
                               {"reference has", "samples"});
  Trajectory moved = p.ref;
  moved.t[10] += 1e-3;
  testing::ExpectErrorContains([&] { EstimateTimeOffset(p.imu, moved); },
                               {"reference sample 10", "IMU's timestamps"});
  testing::ExpectErrorContains([&] { EstimateTimeOffset(p.imu, p.ref, VecX::Ones(3)); },
                               {"mask has 3 samples"});
  ImuLog nan_gyro = p.imu;
  nan_gyro.gyr(100, 1) = std::nan("");
  testing::ExpectErrorContains([&] { EstimateTimeOffset(nan_gyro, p.ref); }, {"IMU log"});
  BodyAlignmentParams bad_range;
  bad_range.max_offset_s = 0.0;
  testing::ExpectErrorContains([&] { EstimateTimeOffset(p.imu, p.ref, VecX(), bad_range); },
                               {"max_offset_s"});
}

TEST(TimeOffsetTest, NanMaskEntriesSelectNothing) {
  // As in eval/metrics: only finite nonzero entries select a sample.
  const Pair p = MakePair(0.7 * kDt);
  const VecX all_nan = VecX::Constant(p.imu.size(), std::nan(""));
  const TimeOffsetEstimate e = EstimateTimeOffset(p.imu, p.ref, all_nan);
  EXPECT_FALSE(e.estimated);
  EXPECT_EQ(e.samples, 0);
}

}  // namespace
}  // namespace mimu::calib
