// Throughput of every filter on one core: samples per second of OrientationFilter::Update()
// (one virtual call per sample, as RunFilter does) on a synthetic 9-axis stream at 100 Hz with
// rotation, noise and a bias. Issue 4 asks GDA, IECF, IECF6, Mahony and DLKF >= 5 M samples/s
// and the EKF >= 2 M samples/s ("items_per_second" in the output).
#include <benchmark/benchmark.h>

#include <random>
#include <string>
#include <vector>

#include "core/conventions.h"
#include "filters/filter.h"

namespace {

constexpr int kSamples = 1 << 16;
constexpr double kRateHz = 100.0;

struct Stream {
  std::vector<mimu::Vec3> gyr, acc, mag;
};

const Stream& TestStream() {
  static const Stream s = [] {
    Stream out;
    std::mt19937 rng(11);
    std::normal_distribution<double> nd;
    mimu::Quat q = mimu::Quat::Identity();
    const mimu::Vec3 field(0.0, 20.0, -45.0);
    for (int k = 0; k < kSamples; ++k) {
      const double t = k / kRateHz;
      const mimu::Vec3 w(std::sin(0.7 * t), 0.8 * std::cos(0.3 * t), 0.5 * std::sin(1.1 * t));
      q = mimu::IntegrateGyroStep(q, w, 1.0 / kRateHz);
      const mimu::Vec3 n(nd(rng), nd(rng), nd(rng));
      out.gyr.push_back(w + 0.01 * n + mimu::Vec3(0.002, -0.001, 0.003));
      out.acc.push_back(q.conjugate() * mimu::RestSpecificForceEnu() + 0.05 * n);
      out.mag.push_back(q.conjugate() * field + 0.3 * n);
    }
    return out;
  }();
  return s;
}

void BM_FilterUpdate(benchmark::State& state, mimu::filters::FilterMethod method) {
  const Stream& s = TestStream();
  auto filter =
      mimu::filters::MakeFilter(mimu::filters::DefaultFilterConfig(method), 1.0 / kRateHz);
  filter->Initialize(s.acc[0], &s.mag[0]);
  int k = 0;
  for (auto _ : state) {
    filter->Update(s.gyr[k], s.acc[k], &s.mag[k]);
    benchmark::DoNotOptimize(filter.get());
    if (++k == kSamples) k = 0;
  }
  benchmark::DoNotOptimize(filter->q());
  state.SetItemsProcessed(state.iterations());
}

void BM_RunFilter(benchmark::State& state, mimu::filters::FilterMethod method) {
  const Stream& s = TestStream();
  mimu::ImuLog log;
  const int n = 20000;
  log.t.resize(n);
  log.gyr.resize(n, 3);
  log.acc.resize(n, 3);
  log.mag.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    log.t[i] = i / kRateHz;
    log.gyr.row(i) = s.gyr[i].transpose();
    log.acc.row(i) = s.acc[i].transpose();
    log.mag.row(i) = s.mag[i].transpose();
  }
  const mimu::filters::FilterConfig config = mimu::filters::DefaultFilterConfig(method);
  for (auto _ : state) {
    benchmark::DoNotOptimize(mimu::filters::RunFilter(config, log));
  }
  state.SetItemsProcessed(state.iterations() * n);
}

const int kRegistered = [] {
  using mimu::filters::FilterMethodName;
  for (const mimu::filters::FilterMethod m : mimu::filters::FilterMethods()) {
    benchmark::RegisterBenchmark((std::string("Update/") + FilterMethodName(m)).c_str(),
                                 BM_FilterUpdate, m);
  }
  for (const mimu::filters::FilterMethod m : mimu::filters::FilterMethods()) {
    benchmark::RegisterBenchmark((std::string("RunFilter/") + FilterMethodName(m)).c_str(),
                                 BM_RunFilter, m)
        ->Unit(benchmark::kMillisecond);
  }
  return 0;
}();

}  // namespace

BENCHMARK_MAIN();
