// Unit tests of every online filter on synthetic logs whose truth is known (synthetic_log.h):
// static level and tilted convergence, constant-rate tracking, the sequence convention (pure
// gyro integration equals core IntegrateGyroStep), heading direction and heading following a
// rotated field, gyro-bias estimation on a static log with known bias, rejection diagnostics.
#include <gtest/gtest.h>

#include <string>
#include <variant>

#include "core/error.h"
#include "filters/filter.h"
#include "filters/gda.h"
#include "tests/filters/synthetic_log.h"

// The public filter headers take typed params only: no JSON library behind them (the JSON edge
// is eval/filter_config.h).
#ifdef INCLUDE_NLOHMANN_JSON_HPP_
#error "a filters/ header includes nlohmann/json.hpp"
#endif

namespace mimu::filters {
namespace {

using testing::FieldEnu;
using testing::MakeLog;
using testing::MakeStaticLog;

constexpr double kRateHz = 100.0;
constexpr double kDt = 1.0 / kRateHz;

bool UsesMag(const std::string& method) { return method != "iecf6"; }

/// The paper's config of `method` (a name).
FilterConfig Config(const std::string& method) {
  return DefaultFilterConfig(ParseFilterMethod(method));
}

/// The same with `edit` applied to its Params struct (a generic callable: every Params struct
/// has the shared fields bias_lowpass, mag_rejection, acc_rejection_threshold, ...).
template <class Edit>
FilterConfig ConfigWith(const std::string& method, Edit edit) {
  FilterConfig c = Config(method);
  std::visit(edit, c.params);
  return c;
}

/// Steady-state jitter floor on noise-free data, deg. Madgwick's GDA steps by β Δt along the
/// normalised gradient even when the gradient is only rounding noise (Madgwick 2011 Eq. 44), so
/// it dithers by about β Δt = 0.1 rad/s · 0.01 s = 0.06° around the truth; the others settle.
double JitterDeg(const std::string& method) { return method == "gda" ? 0.15 : 0.0; }

double InclinationErrorDeg(const Quat& est, const Quat& ref) {
  const Quat e = est * ref.conjugate();  // earth-frame error, BROAD's definition
  return 2.0 * std::acos(std::min(1.0, std::sqrt(e.w() * e.w() + e.z() * e.z()))) * kRadToDeg;
}
double TotalErrorDeg(const Quat& est, const Quat& ref) {
  return AngleBetween(est, ref) * kRadToDeg;
}
double YawDeg(const Quat& q) { return QuatToEulerZyx(q)[2] * kRadToDeg; }

/// Runs a filter over a log, starting from q_start, returns the final orientation.
Quat RunFrom(const FilterConfig& config, const ImuLog& log, const Quat& q_start,
             bool use_mag = true) {
  auto f = MakeFilter(config, log.MeanDt());
  f->Initialize(q_start);
  for (int i = 1; i < log.size(); ++i) {
    const Vec3 mag = log.mag.row(i).transpose();
    f->Update(log.gyr.row(i).transpose(), log.acc.row(i).transpose(), use_mag ? &mag : nullptr);
  }
  return f->q();
}

class FilterTest : public ::testing::TestWithParam<std::string> {};

TEST_P(FilterTest, InitialHeadingIsYawFromEast) {
  // A level sensor whose x axis points north has yaw +90° in ENU (yaw from east, CCW).
  const Quat q_true = QuatFromYaw(kPi / 2);
  const Vec3 acc = q_true.conjugate() * RestSpecificForceEnu();
  const Vec3 mag = q_true.conjugate() * FieldEnu();
  EXPECT_NEAR(mag.x(), FieldEnu().y(), 1e-9);  // the field's north part is along sensor x
  auto f = MakeFilter(Config(GetParam()), kDt);
  f->Initialize(acc, &mag);
  EXPECT_NEAR(YawDeg(f->q()), 90.0, 1e-9);
  EXPECT_LT(TotalErrorDeg(f->q(), q_true), 1e-9);
  // Then it stays there on static data (the magnetic reference direction is right).
  const auto log = MakeStaticLog(3000, kRateHz, q_true);
  const Quat q_end = RunFrom(Config(GetParam()), log.imu, f->q(), UsesMag(GetParam()));
  EXPECT_LT(TotalErrorDeg(q_end, q_true), 0.01 + JitterDeg(GetParam()));
}

TEST_P(FilterTest, PureGyroIntegrationMatchesIntegrateGyroStep) {
  // No accelerometer (zero vector) and no magnetometer: the filter must reproduce the sequence
  // convention q_k = q_{k−1} ⊗ Exp(ω_k Δt) exactly.
  auto f = MakeFilter(ConfigWith(GetParam(), [](auto& p) { p.bias_lowpass.enabled = false; }), kDt);
  const Quat q0 = QuatFromEulerZyx(0.3, -0.2, 1.0);
  f->Initialize(q0);
  Quat q = q0;
  const Vec3 w(0.7, -1.1, 2.3);
  for (int k = 0; k < 2000; ++k) {
    q = IntegrateGyroStep(q, w, kDt);
    f->Update(w, Vec3::Zero(), nullptr);
    ASSERT_LT(AngleBetween(f->q(), q), 1e-9) << "sample " << k;
  }
}

TEST_P(FilterTest, StaticLevelConverges) {
  const Quat q_true = QuatFromEulerZyx(0.0, 0.0, 40.0 * kDegToRad);
  const Quat q_start = q_true * QuatExp(Vec3(0.15, -0.12, 0.25));
  const auto log = MakeStaticLog(60 * 100, kRateHz, q_true, Vec3::Zero(), 0.002, 0.02, 0.2);
  const Quat q_end = RunFrom(Config(GetParam()), log.imu, q_start, UsesMag(GetParam()));
  EXPECT_LT(InclinationErrorDeg(q_end, q_true), 0.3);
  if (UsesMag(GetParam())) {
    EXPECT_LT(TotalErrorDeg(q_end, q_true), 0.5);
  }
}

TEST_P(FilterTest, StaticTiltedConverges) {
  const Quat q_true = QuatFromEulerZyx(35.0 * kDegToRad, -25.0 * kDegToRad, -120.0 * kDegToRad);
  const Quat q_start = q_true * QuatExp(Vec3(-0.2, 0.1, 0.3));
  const auto log = MakeStaticLog(60 * 100, kRateHz, q_true, Vec3::Zero(), 0.002, 0.02, 0.2);
  const Quat q_end = RunFrom(Config(GetParam()), log.imu, q_start, UsesMag(GetParam()));
  EXPECT_LT(InclinationErrorDeg(q_end, q_true), 0.3);
  if (UsesMag(GetParam())) {
    EXPECT_LT(TotalErrorDeg(q_end, q_true), 0.5);
  }
}

TEST_P(FilterTest, InitializeFromAccMagIsTheTruth) {
  const Quat q_true = QuatFromEulerZyx(35.0 * kDegToRad, -25.0 * kDegToRad, -120.0 * kDegToRad);
  const Vec3 acc = q_true.conjugate() * RestSpecificForceEnu();
  const Vec3 mag = q_true.conjugate() * FieldEnu();
  auto f = MakeFilter(Config(GetParam()), kDt);
  f->Initialize(acc, &mag);
  EXPECT_LT(TotalErrorDeg(f->q(), q_true), 1e-9);
  // Without a magnetometer: inclination right, yaw 0.
  f->Initialize(acc, nullptr);
  EXPECT_LT(InclinationErrorDeg(f->q(), q_true), 1e-9);
  EXPECT_NEAR(YawDeg(f->q()), 0.0, 1e-9);
}

TEST_P(FilterTest, ConstantRateRotationIsTracked) {
  const Quat q0 = QuatFromEulerZyx(0.2, 0.1, -0.5);
  const Vec3 w(0.4, -0.3, 0.8);
  const auto log = MakeLog(
      3000, kRateHz, q0, [&](double) { return w; }, [](double) { return FieldEnu(); });
  auto f = MakeFilter(Config(GetParam()), kDt);
  f->Initialize(q0);
  double max_err = 0.0;
  for (int i = 1; i < log.imu.size(); ++i) {
    const Vec3 mag = log.imu.mag.row(i).transpose();
    f->Update(log.imu.gyr.row(i).transpose(), log.imu.acc.row(i).transpose(),
              UsesMag(GetParam()) ? &mag : nullptr);
    max_err = std::max(max_err, TotalErrorDeg(f->q(), log.truth.q(i)));
  }
  EXPECT_LT(max_err, 0.05 + JitterDeg(GetParam()));
}

TEST_P(FilterTest, GyroBiasConvergesOnStaticLog) {
  const Quat q_true = QuatFromEulerZyx(0.1, -0.2, 0.7);
  const Vec3 bias = Vec3(0.5, -0.3, 0.2) * kDegToRad;
  const auto log = MakeStaticLog(60 * 100, kRateHz, q_true, bias, 0.003, 0.02, 0.2);
  auto f = MakeFilter(Config(GetParam()), kDt);
  f->Initialize(q_true);
  for (int i = 1; i < log.imu.size(); ++i) {
    const Vec3 mag = log.imu.mag.row(i).transpose();
    f->Update(log.imu.gyr.row(i).transpose(), log.imu.acc.row(i).transpose(),
              UsesMag(GetParam()) ? &mag : nullptr);
  }
  EXPECT_LT((f->diagnostics().gyr_bias - bias).norm() * kRadToDeg, 0.02)
      << f->diagnostics().gyr_bias.transpose() * kRadToDeg;
  EXPECT_LT(InclinationErrorDeg(f->q(), q_true), 0.3);
}

TEST_P(FilterTest, AccRejectionFlagsExternalAcceleration) {
  // From t = 2 s the accelerometer reads 1.3 g (|a|/g − 1 = 0.3 > 0.1): every later sample is
  // flagged, none before; without a threshold none is.
  const Quat q_true = QuatFromEulerZyx(0.1, 0.05, 0.3);
  auto log = MakeStaticLog(500, kRateHz, q_true);
  constexpr int kFirstAccelerated = 200;
  log.imu.acc.bottomRows(500 - kFirstAccelerated) *= 1.3;
  const Trajectory traj = RunFilter(
      ConfigWith(GetParam(), [](auto& p) { p.acc_rejection_threshold = 0.1; }), log.imu, &q_true);
  const VecX& rejected = *traj.extra.Find("acc_rejected");
  EXPECT_EQ(rejected.head(kFirstAccelerated).sum(), 0.0);
  EXPECT_EQ(rejected.tail(500 - kFirstAccelerated).minCoeff(), 1.0);
  const Trajectory plain = RunFilter(Config(GetParam()), log.imu, &q_true);
  EXPECT_EQ(plain.extra.Find("acc_rejected")->sum(), 0.0);
}

TEST_P(FilterTest, RunFilterOutputsOneRowPerSample) {
  const Quat q_true = QuatFromEulerZyx(0.1, 0.05, 0.3);
  const auto log = MakeStaticLog(500, kRateHz, q_true);
  const Trajectory traj = RunFilter(Config(GetParam()), log.imu);
  ASSERT_EQ(traj.size(), 500);
  EXPECT_EQ(traj.t, log.imu.t);
  ASSERT_TRUE(traj.has_bias());
  ASSERT_NE(traj.extra.Find("mag_rejected"), nullptr);
  ASSERT_NE(traj.extra.Find("acc_rejected"), nullptr);
  traj.Validate("run");
  if (UsesMag(GetParam())) {
    EXPECT_LT(TotalErrorDeg(traj.q(0), q_true), 1e-6);
  }
}

TEST_P(FilterTest, BroadPresetTracksAStaticTiltedSensor) {
  const Quat q_true = QuatFromEulerZyx(0.3, -0.2, 1.0);
  const auto log = MakeStaticLog(3000, kRateHz, q_true);
  const Trajectory traj =
      RunFilter(DefaultFilterConfig(ParseFilterMethod(GetParam()), FilterPreset::kBroad), log.imu);
  EXPECT_LT(TotalErrorDeg(traj.q(traj.size() - 1), q_true), 0.05 + JitterDeg(GetParam()));
}

INSTANTIATE_TEST_SUITE_P(AllMethods, FilterTest,
                         ::testing::Values("gda", "iecf", "iecf6", "dlkf", "ekf", "mahony"),
                         [](const auto& info) { return info.param; });

/// The tests of magnetometer behaviour, over the methods that use it.
class NineAxisFilterTest : public ::testing::TestWithParam<std::string> {};

TEST_P(NineAxisFilterTest, HeadingFollowsRotatedField) {
  // The sensor is static; the earth field turns by +30° about the vertical (seen from above,
  // counter-clockwise). Magnetic north moved by +30°, so the filter's yaw (from magnetic east)
  // must settle at yaw_true − 30°, with the inclination unchanged.
  const Quat q_true = QuatFromEulerZyx(10.0 * kDegToRad, 5.0 * kDegToRad, 20.0 * kDegToRad);
  constexpr double kTurnDeg = 30.0;
  // The EKF with Table 1's σ trusts the gyro (σ_g = 0.001 rad/s) far more than the field
  // (σ_m = 0.2 a.u.): after the initial covariance has shrunk it averages the field over
  // minutes, and it moves part of the turn into its z-bias first. (The DLKF's σ_g of 0.1 rad/s
  // turns it within seconds, filters/dlkf.h.)
  const bool slow = GetParam() == "ekf";
  const double duration_s = slow ? 600.0 : 120.0;
  const auto log = MakeLog(
      static_cast<int>(duration_s * kRateHz), kRateHz, q_true, [](double) { return Vec3::Zero(); },
      [](double t) { return FieldEnu(t < 1.5 ? 0.0 : kTurnDeg * kDegToRad); });
  const Quat q_end = RunFrom(Config(GetParam()), log.imu, q_true);
  EXPECT_NEAR(YawDeg(q_end), 20.0 - kTurnDeg, 0.5);
  EXPECT_LT(InclinationErrorDeg(q_end, q_true), 0.3);
}

TEST_P(NineAxisFilterTest, MagRejectionFlagsMagnitudeJump) {
  // Field magnitude +20 % after 5 s: with the 0.05 a.u. threshold every later sample is flagged
  // and the heading is held by the gyro.
  const Quat q_true = QuatFromEulerZyx(0.1, 0.05, 0.3);
  const auto log = MakeLog(
      2000, kRateHz, q_true, [](double) { return Vec3::Zero(); },
      [](double t) { return t < 5.0 ? FieldEnu() : Vec3(1.2 * FieldEnu(kPi / 4)); });
  const Trajectory traj = RunFilter(
      ConfigWith(GetParam(), [](auto& p) { p.mag_rejection.enabled = true; }), log.imu, &q_true);
  const VecX& rejected = *traj.extra.Find("mag_rejected");
  EXPECT_EQ(rejected.head(499).sum(), 0.0);
  EXPECT_EQ(rejected.tail(1500).minCoeff(), 1.0);
  EXPECT_LT(TotalErrorDeg(traj.q(traj.size() - 1), q_true), 0.05 + JitterDeg(GetParam()));
}

TEST_P(NineAxisFilterTest, AllZeroMagnetometerIsAnError) {
  // Zeros throughout mean no magnetometer: a 9-axis method must say so, not run as 6-axis.
  const Quat q_true = QuatFromEulerZyx(0.1, 0.05, 0.3);
  auto log = MakeLog(
      200, kRateHz, q_true, [](double) { return Vec3::Zero(); }, [](double) { return FieldEnu(); });
  log.imu.mag.setZero();
  try {
    RunFilter(Config(GetParam()), log.imu);
    FAIL() << "no error for an all-zero magnetometer";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("reads zero in every sample"), std::string::npos)
        << e.what();
  }
  EXPECT_NO_THROW(RunFilter(Config("iecf6"), log.imu));  // 6-axis: the magnetometer is not used
  log.imu.mag.row(100) = FieldEnu().transpose();         // one real sample: zeros are skipped gaps
  EXPECT_NO_THROW(RunFilter(Config(GetParam()), log.imu));
}

INSTANTIATE_TEST_SUITE_P(NineAxisMethods, NineAxisFilterTest,
                         ::testing::ValuesIn(FilterMethodNames(NineAxisFilterMethods())),
                         [](const auto& info) { return info.param; });

TEST(MakeFilter, NonPositiveSampleTimeIsAnError) {
  EXPECT_THROW(MakeFilter(Config("gda"), 0.0), Error);
  EXPECT_THROW(MakeFilter(Config("gda"), -0.01), Error);
}

TEST(QuatFromAccMag, MatchesTruthOverRandomOrientations) {
  std::mt19937 rng(7);
  std::normal_distribution<double> nd;
  for (int i = 0; i < 200; ++i) {
    const Quat q = Quat(nd(rng), nd(rng), nd(rng), nd(rng)).normalized();
    const Vec3 acc = q.conjugate() * RestSpecificForceEnu();
    const Vec3 mag = q.conjugate() * FieldEnu();
    EXPECT_LT(AngleBetween(QuatFromAccMag(acc, &mag), q), 1e-9);
  }
}

}  // namespace
}  // namespace mimu::filters

namespace mimu::filters {
namespace {

TEST(Gda, ObjectiveIsZeroAtTheTruthWithFullLengthFieldReference) {
  // Madgwick 2011 Eq. 45–46: b = [0, |h_xy|, 0, h_z] enters f_b as 2b_x(½ − q_2² − q_3²) + ...,
  // i.e. R^T b with the measured field's length. The copied C code's halved reference would
  // leave |f_b| = 0.5 at the truth.
  std::mt19937 rng(3);
  std::normal_distribution<double> nd;
  for (int i = 0; i < 100; ++i) {
    const Quat q = Quat(nd(rng), nd(rng), nd(rng), nd(rng)).normalized();
    const Vec3 acc = q.conjugate() * RestSpecificForceEnu();
    const Vec3 mag = q.conjugate() * testing::FieldEnu();
    EXPECT_LT(GdaFilter::Objective(q, acc, mag).norm(), 1e-12);
    // A heading error ψ (earth-frame yaw): f_g stays 0 and b follows h, so
    // |f_b| = |Rz(−ψ) ĥ − ĥ| = 2 sin(ψ/2) cos(dip) for the unit field ĥ.
    constexpr double kPsi = 0.1;
    const Quat q_off = QuatFromYaw(kPsi) * q;
    const auto f = GdaFilter::Objective(q_off, acc, mag);
    EXPECT_LT(f.head<3>().norm(), 1e-12);
    EXPECT_NEAR(f.tail<3>().norm(),
                2.0 * std::sin(kPsi / 2) * std::cos(testing::kDipDeg * kDegToRad), 1e-12);
  }
}

}  // namespace
}  // namespace mimu::filters
