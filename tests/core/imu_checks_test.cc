// core/imu_checks.h: one clean synthetic log without findings, and a table of bad variants,
// each with the words its finding must contain. The log: 100 Hz, 40 s, a turn of ±2 rad/s
// about a slowly wandering axis, gravity (9.81 m/s²) and a 50 µT field seen through a
// first-order orientation, with noise, so that no value repeats.
#include "core/imu_checks.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "core/conventions.h"

namespace mimu {
namespace {

ImuLog CleanLog() {
  const int n = 4000;
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  ImuLog log;
  log.t.resize(n);
  log.gyr.resize(n, 3);
  log.acc.resize(n, 3);
  log.mag.resize(n, 3);
  Quat q = Quat::Identity();
  for (int i = 0; i < n; ++i) {
    const double t = 0.01 * i;
    log.t[i] = t;
    const Vec3 w =
        2.0 * std::sin(0.5 * t) * Vec3(std::cos(0.1 * t), std::sin(0.1 * t), 0.3).normalized();
    q = (q * QuatExp(w * 0.01)).normalized();
    log.gyr.row(i) = (w + 0.01 * Vec3(g(rng), g(rng), g(rng))).transpose();
    log.acc.row(i) =
        (q.conjugate() * Vec3(0, 0, kGravity) + 0.05 * Vec3(g(rng), g(rng), g(rng))).transpose();
    log.mag.row(i) =
        (q.conjugate() * Vec3(0.0, 20.0, -45.8) + 0.2 * Vec3(g(rng), g(rng), g(rng))).transpose();
  }
  return log;
}

std::string Joined(const std::vector<std::string>& f) {
  std::string s;
  for (const std::string& x : f) s += x + "\n";
  return s;
}

TEST(ImuChecksTest, CleanLogHasNoFindings) {
  EXPECT_EQ(Joined(CheckImuLog(CleanLog(), "clean.csv")), "");
}

struct BadCase {
  const char* name;
  std::function<void(ImuLog*)> spoil;
  std::vector<std::string> expected;  ///< substrings of the one finding
};

TEST(ImuChecksTest, EachBadVariantIsFoundWithItsEvidence) {
  const std::vector<BadCase> cases = {
      {"gyro in deg/s",
       [](ImuLog* l) { l->gyr *= kRadToDeg; },
       {"bad.csv: ", "gyroscope", "deg/s", "rad/s"}},
      {"accelerometer in g",
       [](ImuLog* l) { l->acc /= kGravity; },
       {"accelerometer", "in g", "m/s²"}},
      {"accelerometer scaled by half",
       [](ImuLog* l) { l->acc *= 0.5; },
       {"accelerometer", "far from gravity"}},
      {"magnetometer in gauss", [](ImuLog* l) { l->mag /= 100.0; }, {"magnetometer", "gauss"}},
      {"magnetometer in milligauss", [](ImuLog* l) { l->mag *= 10.0; }, {"milligauss"}},
      {"magnetometer in nT", [](ImuLog* l) { l->mag *= 1000.0; }, {"nT"}},
      {"magnetometer three times the earth's field",
       [](ImuLog* l) { l->mag *= 3.0; },
       {"magnetometer", "far from the earth"}},
      {"a 5 s hole in the timestamps",
       [](ImuLog* l) {
         for (int i = 1000; i < l->size(); ++i) l->t[i] += 5.0;
       },
       {"1 timestamp gap", "before row 1001", "(t = 15 s, after t = 9.99 s)", "longest 5.01 s"}},
      {"a saturated gyro axis",
       [](ImuLog* l) {
         for (int i = 0; i < l->size(); ++i) l->gyr(i, 0) = std::min(l->gyr(i, 0), 1.5);
       },
       {"gyr_x", "extreme 1.5", "saturated"}},
  };
  for (const BadCase& c : cases) {
    ImuLog log = CleanLog();
    c.spoil(&log);
    const std::vector<std::string> f = CheckImuLog(log, "bad.csv");
    ASSERT_EQ(f.size(), 1u) << c.name << ":\n" << Joined(f);
    for (const std::string& e : c.expected) {
      EXPECT_NE(f[0].find(e), std::string::npos) << c.name << ": '" << e << "' not in " << f[0];
    }
  }
}

TEST(ImuChecksTest, ASlowerSensorHoldingItsReadingsIsNotSaturation) {
  // The magnetometer read every 4th row and held (as BROAD's), with its extremes held too.
  ImuLog log = CleanLog();
  for (int i = 0; i < log.size(); ++i) log.mag.row(i) = log.mag.row(i - i % 4);
  EXPECT_EQ(Joined(CheckImuLog(log, "held.csv")), "");
  // Held for 4 rows, a flat top of 9 (more than twice that) is saturation.
  for (int i = 100; i < 109; ++i) log.mag(i, 1) = log.mag.col(1).maxCoeff();
  EXPECT_NE(Joined(CheckImuLog(log, "held.csv")).find("mag_y"), std::string::npos);
}

}  // namespace
}  // namespace mimu
