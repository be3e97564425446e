// Wall time of calibration from a log (calib/calibrate.h: gyro bias, accelerometer from static
// poses, full magnetometer fit with the inertial-aided step) on 100 000 samples of the
// simulated calibration routine (360 poses instead of 24, so the log is a routine throughout
// rather than one held pose), at the default params (hard-iron segments auto), and with the
// segments off. Target (issue 13): under 0.5 s.
#include <benchmark/benchmark.h>

#include "calib/calibrate.h"
#include "core/io/broad_mat.h"
#include "sim/scenarios.h"

namespace {

constexpr int kSamples = 100000;

mimu::ImuLog Log() {
  mimu::sim::SimParams p = mimu::sim::DefaultSimParams(mimu::sim::Scenario::kCalibration);
  p.scenario.calibration.orientations = 360;
  const mimu::sim::SimOutput out = mimu::sim::RunScenario(mimu::sim::Scenario::kCalibration, 1, p);
  mimu::ImuLog log = out.imu;
  const int n = std::min(kSamples, log.size());
  log.t.conservativeResize(n);
  log.gyr.conservativeResize(n, 3);
  log.acc.conservativeResize(n, 3);
  log.mag.conservativeResize(n, 3);
  return log;
}

void BM_CalibrateFromLog(benchmark::State& state) {
  const mimu::ImuLog log = Log();
  state.counters["samples"] = log.size();
  for (auto _ : state) {
    const mimu::calib::CalibrationResult r = mimu::calib::CalibrateFromLog(log, {});
    benchmark::DoNotOptimize(r.calibration.mag_hard_iron);
  }
}
BENCHMARK(BM_CalibrateFromLog)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// The same with --hard-iron-segments off: the share of the change-point detection (the default
// auto runs it; the routine has no change point, so it ends there).
void BM_CalibrateFromLogSegmentsOff(benchmark::State& state) {
  const mimu::ImuLog log = Log();
  mimu::calib::CalibrateOptions off;
  off.hard_iron_segments = mimu::calib::HardIronSegmentsMode::kOff;
  state.counters["samples"] = log.size();
  for (auto _ : state) {
    const mimu::calib::CalibrationResult r = mimu::calib::CalibrateFromLog(log, off);
    benchmark::DoNotOptimize(r.calibration.mag_hard_iron);
  }
}
BENCHMARK(BM_CalibrateFromLogSegmentsOff)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
