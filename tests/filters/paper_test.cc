// The qualitative findings of Fan, Li, Liu 2018 (Sensors 18:76, Section 4, Table 5) on the
// simulated standardized tests (sim/scenarios.h), each log calibrated with the simulator's true
// calibration first (the paper feeds calibrated data to every filter, Figure 1):
//   B (Section 4.2): roll/pitch of GDA and EKF move by more than 0.5° when a magnet approaches
//     a static sensor, those of IECF and DLKF by less than 0.1° (rejection disabled in all, as
//     in Section 3.2; paper: GDA 3.08°/0.41°, EKF 1.24°/1.20°, DLKF and IECF "nearly unchanged").
//   C (Section 4.3): with its magnitude rejection IECF keeps yaw within 1° over 20 min of strong
//     disturbance (paper: 0.186°), GDA, EKF and DLKF without rejection deviate by more than 10°
//     (paper: 21.4–21.7°).
//   D (Section 4.4, Fig. 12c): a small disturbance below every threshold, at rest: GDA, IECF and
//     DLKF follow the new field within 10 s ("yaw angles diverge to new magnetic field
//     direction within 10 s"), and all four deviate by more than 5° (paper: 5.67–5.74°, Poor
//     in Table 5). EKF is not timed: with Table 1's σ it takes about 22 s here.
//   E (Section 4.5, Table 4): IECF6 (no magnetometer, heading from the clean start) has a lower
//     yaw RMSE than IECF with the 0.05 a.u. threshold rejection.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <variant>

#include "eval/metrics.h"
#include "eval/paper_tests.h"
#include "filters/filter.h"
#include "sim/scenario_json.h"
#include "sim/scenarios.h"

namespace mimu::filters {
namespace {

// Table 1's parameters (preset kPaper), explicitly.
FilterConfig Paper(const std::string& method) {
  return DefaultFilterConfig(ParseFilterMethod(method), FilterPreset::kPaper);
}

/// Table 1's parameters with the magnetic rejection switched on (at `threshold`, a.u.) or off.
FilterConfig PaperWithRejection(const std::string& method, bool enabled, double threshold = 0.05) {
  FilterConfig c = Paper(method);
  std::visit(
      [&](auto& p) {
        p.mag_rejection.enabled = enabled;
        p.mag_rejection.magnitude_threshold = threshold;
      },
      c.params);
  return c;
}

FilterConfig NoRejection(const std::string& method) { return PaperWithRejection(method, false); }

struct SimRun {
  sim::SimOutput sim;
  ImuLog calibrated;
};

SimRun Simulate(const std::string& scenario, uint64_t seed) {
  SimRun r;
  r.sim = sim::RunScenario(scenario, seed);
  r.calibrated = r.sim.true_calibration.Apply(r.sim.imu);
  return r;
}

/// Start of the first disturbance episode, s.
double FirstDisturbance(const sim::SimOutput& s) {
  EXPECT_FALSE(s.events.empty());
  double t = 1e9;
  for (const auto& e : s.events) t = std::min(t, e.start_s);
  return t;
}

class PaperTestB : public ::testing::TestWithParam<uint64_t> {};

TEST_P(PaperTestB, AttitudeDecoupledInIecfAndDlkfOnly) {
  const SimRun r = Simulate("B", GetParam());
  const double t0 = FirstDisturbance(r.sim) - 0.5;
  for (const std::string method : {"gda", "ekf", "iecf", "dlkf"}) {
    const Trajectory est = RunFilter(NoRejection(method), r.calibrated);
    const eval::EulerDeviation dev = eval::MaxEulerDeviation(est, t0, est.t[est.size() - 1]);
    const double attitude_dev = std::max(dev.max_abs_deg[0], dev.max_abs_deg[1]);
    if (method == "gda" || method == "ekf") {
      EXPECT_GT(attitude_dev, 0.5)
          << method << " roll/pitch deviation " << dev.max_abs_deg.head<2>().transpose();
    } else {
      EXPECT_LT(attitude_dev, 0.1)
          << method << " roll/pitch deviation " << dev.max_abs_deg.head<2>().transpose();
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds, PaperTestB, ::testing::Values(1, 2, 3));

TEST(PaperTestC, IecfRejectionHoldsYawOthersFollowTheDisturbedField) {
  const SimRun r = Simulate("C", 1);
  const double t0 = FirstDisturbance(r.sim) - 1.0;
  const double t1 = r.calibrated.t[r.calibrated.size() - 1];
  ASSERT_GT(t1 - t0, 19.0 * 60.0);
  {
    const Trajectory est = RunFilter(Paper("iecf"), r.calibrated);  // rejection on by default
    const double yaw_dev = eval::MaxEulerDeviation(est, t0, t1).max_abs_deg[2];
    EXPECT_LT(yaw_dev, 1.0) << "iecf";
  }
  for (const std::string method : {"gda", "ekf", "dlkf"}) {
    const Trajectory est = RunFilter(NoRejection(method), r.calibrated);
    const double yaw_dev = eval::MaxEulerDeviation(est, t0, t1).max_abs_deg[2];
    EXPECT_GT(yaw_dev, 10.0) << method;
  }
}

class PaperTestD : public ::testing::TestWithParam<uint64_t> {};

TEST_P(PaperTestD, EveryFilterAdoptsTheSmallDisturbance) {
  const sim::SimOutput sim = eval::SimulatePaperTest("D", GetParam());
  for (const std::string method : {"gda", "iecf", "dlkf", "ekf"}) {
    const eval::PaperTestResult r = eval::RunPaperTestMethod(sim, method, {});
    EXPECT_GT(r.deviation.max_abs_deg[2], 5.0) << method;
    if (method != "ekf") {
      EXPECT_LT(r.convergence_s, 10.0) << method;
    }
  }
  // The DLKF with Table 1's σ_g = 0.001 read as a rate noise (Q = Δt² σ_g²) is the slow filter
  // the paper does not describe: it has not turned 90 % of the way after 10 s.
  const eval::PaperTestResult slow =
      eval::RunPaperTestMethod(sim, "dlkf", {{"gyr_noise_rad_s", 0.001}});
  EXPECT_GT(slow.convergence_s, 10.0);
}

INSTANTIATE_TEST_SUITE_P(Seeds, PaperTestD, ::testing::Values(1, 2));

class PaperTestE : public ::testing::TestWithParam<std::tuple<std::string, uint64_t>> {};

TEST_P(PaperTestE, SixAxisYawBeatsThresholdRejection) {
  const SimRun r = Simulate(std::get<0>(GetParam()), std::get<1>(GetParam()));
  const FilterConfig rejection = PaperWithRejection("iecf", true, 0.05);
  const double yaw_iecf =
      eval::ScoreOrientation(RunFilter(rejection, r.calibrated), r.sim.truth).all.yaw_deg;
  const double yaw_iecf6 =
      eval::ScoreOrientation(RunFilter(Paper("iecf6"), r.calibrated), r.sim.truth).all.yaw_deg;
  EXPECT_LT(yaw_iecf6, yaw_iecf);
}

INSTANTIATE_TEST_SUITE_P(DurationsAndSeeds, PaperTestE,
                         ::testing::Combine(::testing::Values("E10", "E30", "E60"),
                                            ::testing::Values(1, 2)));

}  // namespace
}  // namespace mimu::filters
