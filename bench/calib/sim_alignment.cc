// Issue 14's simulated figures: for seeds 1..N of the simulated "alignment" scenario (100 Hz
// IMU, 120 Hz mocap with its own clock, drift and world), the errors of `mimu align`'s
// alignment (calib::AlignMocap) against the simulator's truth (eval::CompareAlignment), from the
// mocap's quaternions and from its markers (noise and dropouts), on the default 37 s procedure
// with the time offset alone and on a 10-minute log (the procedure repeated) with the drift.
// The IMU log is calibrated with the simulator's true calibration, as `mimu calibrate` would.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <exception>

#include "calib/alignment.h"
#include "eval/alignment_scoring.h"
#include "sim/scenario_id.h"
#include "sim/scenarios.h"

namespace {

using mimu::sim::SimOutput;

void Run(const char* label, int seeds, bool markers, bool drift, int repeats) {
  for (int seed = 1; seed <= seeds; ++seed) {
    mimu::sim::SimParams sp = mimu::sim::DefaultSimParams(mimu::sim::Scenario::kAlignment);
    sp.scenario.alignment.repeats = repeats;
    if (!markers) sp.mocap.num_markers = 0;
    const SimOutput sim = mimu::sim::RunScenario(mimu::sim::Scenario::kAlignment, seed, sp);
    const mimu::ImuLog imu = sim.true_calibration.Apply(sim.imu);
    mimu::calib::AlignmentParams ap;
    ap.body.estimate_drift = drift;
    ap.orientation_from = markers ? mimu::calib::OrientationSource::kMarkers
                                  : mimu::calib::OrientationSource::kQuaternions;
    try {
      const auto t0 = std::chrono::steady_clock::now();
      const mimu::calib::AlignmentResult r = mimu::calib::AlignMocap(imu, sim.mocap, ap);
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      std::printf("%-28s seed %d: %s [%d IMU samples, %.0f ms]\n", label, seed,
                  mimu::eval::FormatAlignmentErrors(mimu::eval::CompareAlignment(r, sim)).c_str(),
                  imu.size(), ms);
      for (const std::string& w : r.body.warnings) std::printf("    warning: %s\n", w.c_str());
      for (const std::string& w : r.world.warnings) std::printf("    warning: %s\n", w.c_str());
    } catch (const std::exception& e) {
      std::printf("%-28s seed %d: refused: %s\n", label, seed, e.what());
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("Alignment errors against the simulator's truth (quaternions and markers)");
  int seeds = 5;
  app.add_option("--seeds", seeds, "seeds 1..N (default 5)")->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  Run("quaternions, 37 s", seeds, false, false, 1);
  Run("quaternions, 37 s, drift", seeds, false, true, 1);
  Run("markers, 37 s, drift", seeds, true, true, 1);
  Run("quaternions, 10 min, drift", seeds, false, true, 22);
  Run("markers, 10 min, drift", seeds, true, true, 22);
  return 0;
}
