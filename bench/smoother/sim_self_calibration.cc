// The smoother on raw (uncalibrated) simulated logs of the paper's tests against the same logs
// calibrated with the simulator's true calibration (issue 15's self-calibration figures): per
// test and seed, the headline figure of Fan et al. 2018's Table 5 rating (eval/paper_tests.h:
// max roll/pitch/yaw RMSE for A and E, yaw max deviation for C and D) for the raw log smoothed
// with the defaults and no calibration, and for the calibrated log; then their difference.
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
    std::printf("%-5s %4s  %-26s %10s %10s %8s  %s\n", "test", "seed", "headline", "raw [deg]",
                "true [deg]", "diff", "raw rating / magnetometer self-calibration");
    std::stringstream ss(tests);
    for (std::string test; std::getline(ss, test, ',');) {
      for (int seed = 1; seed <= seeds; ++seed) {
        const sim::SimOutput sim = eval::SimulatePaperTest(test, seed);
        const smoother::SmootherResult raw = smoother::Smooth(sim.imu, params);
        const smoother::SmootherResult cal = smoother::Smooth(eval::CalibratedLog(sim), params);
        const eval::PaperTestResult r = eval::ScorePaperTest(sim, raw.trajectory);
        const eval::PaperTestResult c = eval::ScorePaperTest(sim, cal.trajectory);
        std::printf(
            "%-5s %4d  %-26s %10.3f %10.3f %+8.3f  %s / %s (held-out spread %.4f -> %.4f)\n",
            test.c_str(), seed, eval::HeadlineDescription(r.headline).c_str(), r.headline_deg,
            c.headline_deg, r.headline_deg - c.headline_deg, eval::RatingName(r.rating),
            (raw.summary.self_calibration.decision + " " + raw.summary.self_calibration.fit_type +
             " " + raw.summary.self_calibration.reason.substr(0, 90))
                .c_str(),
            raw.summary.self_calibration.spread_before, raw.summary.self_calibration.spread_after);
      }
    }
  } catch (const Error& e) {
    std::cerr << "sim_self_calibration: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
