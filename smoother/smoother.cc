// Smooth(): the stages of smoother/stages.h in order.
#include "smoother/smoother.h"

#include <chrono>
#include <string>

#include "core/error.h"
#include "smoother/stages.h"

namespace mimu::smoother {

/// Fewer samples than this cannot make two knots and a solve.
constexpr int kMinSamples = 10;

SmootherResult Smooth(const ImuLog& log_in, const SmootherParams& p) {
  const auto t_start = std::chrono::steady_clock::now();
  p.Validate("Smooth()");
  log_in.Validate("smoother input");
  if (log_in.size() < kMinSamples) {
    throw Error("smoother input: needs at least " + std::to_string(kMinSamples) + " samples, got " +
                std::to_string(log_in.size()));
  }
  internal::Context c(p);
  internal::PrepareMagnetometer(log_in, &c);
  internal::Discretise(&c);
  internal::Initialise(&c);
  c.rest = internal::DetectRest(*c.log, p.rest);
  internal::PreintegrateAll(&c);
  internal::InitMagnetometer(&c);
  for (int it = 0; it < p.solver.outer_iterations; ++it) {
    if (it > 0) internal::PreintegrateAll(&c);  // relinearise the gyro at the current bias
    ceres::Problem::Options popts;
    popts.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(popts);
    internal::BuildProblem(&c, &problem);
    internal::SolveProblem(it, &c, &problem);
    if (!c.last.IsSolutionUsable()) break;
    if (it + 1 < p.solver.outer_iterations) internal::DetectDisturbances(it, &c);
  }
  SmootherResult result = internal::MakeResult(&c);
  result.summary.total_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return result;
}

}  // namespace mimu::smoother
