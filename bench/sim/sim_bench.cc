// Simulator speed. Issue 3: generating scenario C (20 min at 100 Hz, 120 001 samples, plus
// 144 000 mocap frames) takes under 2 s. WriteScenario (CSV + JSON) is timed separately.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "sim/scenarios.h"

namespace {

void BM_RunScenarioC(benchmark::State& state) {
  for (auto _ : state) {
    mimu::sim::SimOutput out = mimu::sim::RunScenario(mimu::sim::Scenario::kC, 1);
    benchmark::DoNotOptimize(out.imu.gyr.data());
    state.counters["imu_samples"] = out.imu.size();
    state.counters["mocap_frames"] = out.mocap.size();
  }
}
BENCHMARK(BM_RunScenarioC)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_RunScenarioC286Hz(benchmark::State& state) {
  mimu::sim::SimParams p = mimu::sim::DefaultSimParams(mimu::sim::Scenario::kC);
  p.rate_hz = 2000.0 / 7.0;
  for (auto _ : state) {
    mimu::sim::SimOutput out = mimu::sim::RunScenario(mimu::sim::Scenario::kC, 1, p);
    benchmark::DoNotOptimize(out.imu.gyr.data());
    state.counters["imu_samples"] = out.imu.size();
  }
}
BENCHMARK(BM_RunScenarioC286Hz)->Unit(benchmark::kMillisecond);

void BM_WriteScenarioC(benchmark::State& state) {
  const mimu::sim::SimOutput out = mimu::sim::RunScenario(mimu::sim::Scenario::kC, 1);
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("mimu_sim_bench_" + std::to_string(::getpid())))
          .string();
  for (auto _ : state) mimu::sim::WriteScenario(out, dir);
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_WriteScenarioC)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
