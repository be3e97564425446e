// Smooth(): the stages of smoother/stages.h in order.
#include "smoother/smoother.h"

#include <chrono>
#include <memory>
#include <string>

#include "core/error.h"
#include "smoother/stages.h"

namespace mimu::smoother {

/// Fewer samples than this cannot make two knots and a solve.
constexpr int kMinSamples = 10;

namespace {

/// Adds the wall time since the last call (or construction) to a stage's total, s.
class StageClock {
 public:
  StageClock() : last_(std::chrono::steady_clock::now()) {}
  void Add(double* stage_s) {
    const auto now = std::chrono::steady_clock::now();
    *stage_s += std::chrono::duration<double>(now - last_).count();
    last_ = now;
  }

 private:
  std::chrono::steady_clock::time_point last_;
};

}  // namespace

SmootherResult Smooth(const ImuLog& log_in, const SmootherParams& p) {
  const auto t_start = std::chrono::steady_clock::now();
  p.Validate("Smooth()");
  log_in.Validate("smoother input");
  if (log_in.size() < kMinSamples) {
    throw Error("smoother input: needs at least " + std::to_string(kMinSamples) + " samples, got " +
                std::to_string(log_in.size()));
  }
  StageTimes times;
  StageClock clock;
  internal::Context c(p);
  internal::PrepareMagnetometer(log_in, &c);
  clock.Add(&times.prepare_magnetometer);
  internal::Discretise(&c);
  internal::Initialise(&c);
  clock.Add(&times.initialise);
  c.rest = internal::DetectRest(*c.log, p.rest);
  clock.Add(&times.rest);
  internal::PreintegrateAll(&c);
  clock.Add(&times.preintegration);
  internal::InitMagnetometer(&c);
  clock.Add(&times.init_magnetometer);
  for (int it = 0; it < p.solver.outer_iterations; ++it) {
    if (it > 0) {
      internal::PreintegrateAll(&c);  // relinearise the gyro at the current bias
      clock.Add(&times.preintegration);
    }
    ceres::Problem::Options popts;
    popts.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    auto problem = std::make_unique<ceres::Problem>(popts);
    internal::BuildProblem(&c, problem.get());
    clock.Add(&times.build_problem);
    internal::SolveProblem(it, &c, problem.get());
    clock.Add(&times.solve);
    problem.reset();  // its cost and loss functions, counted with the building
    clock.Add(&times.build_problem);
    if (!c.last.IsSolutionUsable()) break;
    if (it + 1 < p.solver.outer_iterations) {
      internal::DetectDisturbances(it, &c);
      clock.Add(&times.detect_disturbances);
    }
  }
  SmootherResult result = internal::MakeResult(&c);
  clock.Add(&times.result);
  result.summary.stage_times = times;
  result.summary.total_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return result;
}

}  // namespace mimu::smoother
