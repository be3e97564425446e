// Issue 13's simulated figures: for seeds 1..N of the simulated "calibration" scenario, the
// errors of `mimu calibrate`'s default calibration (calib::CalibrateFromLog) against the
// simulator's truth (eval::CompareCalibration), on the clean log and with 10 % of the samples
// magnetically disturbed (eval::DisturbTenPercent).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "calib/calibrate.h"
#include "eval/calibration_scoring.h"
#include "sim/scenario_id.h"
#include "sim/scenarios.h"

int main(int argc, char** argv) {
  CLI::App app("Calibration errors against the simulator's truth, clean and 10 % disturbed");
  int seeds = 5;
  app.add_option("--seeds", seeds, "seeds 1..N (default 5)")->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  for (const bool disturbed : {false, true}) {
    for (int seed = 1; seed <= seeds; ++seed) {
      mimu::sim::SimOutput sim = mimu::sim::RunScenario(mimu::sim::Scenario::kCalibration, seed);
      if (disturbed) mimu::eval::DisturbTenPercent(seed, &sim);
      const char* what = disturbed ? "disturbed" : "clean";
      try {
        const mimu::calib::CalibrationResult r = mimu::calib::CalibrateFromLog(sim.imu, {});
        const char* fit = r.mag ? mimu::calib::MagFitTypeName(r.mag->type) : "none";
        std::printf(
            "%-9s seed %d (%s): %s\n", what, seed, fit,
            mimu::eval::FormatCalibrationErrors(mimu::eval::CompareCalibration(r.calibration, sim))
                .c_str());
      } catch (const std::exception& e) {
        std::printf("%-9s seed %d: refused: %s\n", what, seed, e.what());
      }
    }
  }
  return 0;
}
