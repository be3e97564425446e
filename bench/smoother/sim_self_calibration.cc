// The smoother on raw (uncalibrated) simulated logs of the paper's tests against the same logs
// calibrated with the simulator's true calibration (issue 15's self-calibration figures): per
// test and seed, the headline figure of Fan et al. 2018's Table 5 rating (eval/paper_tests.h:
// max roll/pitch/yaw RMSE for A and E, yaw max deviation for C and D) for the raw log smoothed
// with the defaults and no calibration, and for the calibrated log; then their difference, and
// how much the calibrated log's headline moves with the self-calibration off (issue 15:
// calibrated logs unchanged within 0.02°). Then, per seed, test A calibrated with an
// earth-fixed field of 0.3 F added over its first 20 s (a log that starts beside a magnet),
// smoothed with the reference source "auto" (default) and "window".
//
//   sim_self_calibration [--tests A,C,E60] [--seeds N] [--params SMOOTHER.json]
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/io/json_io.h"
#include "core/params_json.h"
#include "eval/paper_tests.h"
#include "smoother/smoother.h"

int main(int argc, char** argv) {
  using namespace mimu;
  CLI::App app("smoother on raw vs truly calibrated simulated tests");
  std::string tests = "A,C,E60", params_path;
  int seeds = 3;
  app.add_option("--tests", tests, "comma-separated tests");
  app.add_option("--seeds", seeds, "seeds 1..N")->check(CLI::PositiveNumber);
  app.add_option("--params", params_path, "smoother params JSON for both runs");
  CLI11_PARSE(app, argc, argv);
  try {
    const smoother::SmootherParams params = params_path.empty()
                                                ? smoother::SmootherParams()
                                                : io::ParamsFromJson<smoother::SmootherParams>(
                                                      io::ReadJsonFile(params_path), params_path);
    std::printf("%-5s %4s  %-26s %10s %10s %8s %10s  %s\n", "test", "seed", "headline", "raw [deg]",
                "true [deg]", "diff", "true on-off", "raw rating / magnetometer self-calibration");
    std::stringstream ss(tests);
    for (std::string test; std::getline(ss, test, ',');) {
      for (int seed = 1; seed <= seeds; ++seed) {
        const sim::SimOutput sim = eval::SimulatePaperTest(test, seed);
        const smoother::SmootherResult raw = smoother::Smooth(sim.imu, params);
        const smoother::SmootherResult cal = smoother::Smooth(eval::CalibratedLog(sim), params);
        const eval::PaperTestResult r = eval::ScorePaperTest(sim, raw.trajectory);
        const eval::PaperTestResult c = eval::ScorePaperTest(sim, cal.trajectory);
        smoother::SmootherParams off = params;
        off.magnetometer.self_calibration.mode = smoother::SelfCalibrationMode::kOff;
        const double cal_off_deg =
            eval::ScorePaperTest(sim, smoother::Smooth(eval::CalibratedLog(sim), off).trajectory)
                .headline_deg;
        std::printf(
            "%-5s %4d  %-26s %10.3f %10.3f %+8.3f %+10.4f  %s / %s (held-out spread %.4f -> "
            "%.4f, noise %.4f)\n",
            test.c_str(), seed, eval::HeadlineDescription(r.headline).c_str(), r.headline_deg,
            c.headline_deg, r.headline_deg - c.headline_deg, c.headline_deg - cal_off_deg,
            eval::RatingName(r.rating),
            (raw.summary.self_calibration.decision + " " + raw.summary.self_calibration.fit_type +
             " " + raw.summary.self_calibration.reason.substr(0, 90))
                .c_str(),
            raw.summary.self_calibration.spread_before, raw.summary.self_calibration.spread_after,
            raw.summary.self_calibration.noise_spread);
      }
    }
    std::printf(
        "\nA, calibrated, 0.3 F earth-fixed field over the first 20 s (max roll/pitch/yaw "
        "RMSE, deg):\n%4s %10s %10s %s\n",
        "seed", "auto", "window", "reference from start / orientations start, dominant");
    for (int seed = 1; seed <= seeds; ++seed) {
      const sim::SimOutput sim = eval::SimulatePaperTest("A", seed);
      ImuLog log = eval::CalibratedLog(sim);
      double F = 0.0;
      for (int k = 0; k < 100; ++k) F += log.mag.row(k).norm() / 100.0;
      const Vec3 d_E = Vec3(0.25, -0.15, 0.1) * F;
      for (int k = 0; k < log.size() && log.t[k] < 20.0; ++k) {
        log.mag.row(k) += (sim.truth.q(k).conjugate() * d_E).transpose();
      }
      smoother::SmootherParams window = params;
      window.magnetometer.reference.source = smoother::ReferenceSource::kWindow;
      const smoother::SmootherResult a = smoother::Smooth(log, params);
      const smoother::SmootherResult w = smoother::Smooth(log, window);
      std::printf("%4d %10.3f %10.3f %s / %d, %d\n", seed,
                  eval::ScorePaperTest(sim, a.trajectory).headline_deg,
                  eval::ScorePaperTest(sim, w.trajectory).headline_deg,
                  a.summary.reference_from_start ? "yes" : "no",
                  a.summary.reference_start_directions, a.summary.reference_dominant_directions);
    }
  } catch (const Error& e) {
    std::cerr << "sim_self_calibration: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
