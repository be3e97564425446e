// Method dispatch for evaluation: one estimator interface over the online filters
// (filters/filter.h) and the batch smoother (smoother/smoother.h), so that runners, benchmarks
// and the `mimu evaluate` / `mimu demo` commands treat every method alike.
#ifndef MIMU_EVAL_ESTIMATORS_H_
#define MIMU_EVAL_ESTIMATORS_H_

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/types.h"

namespace mimu::eval {

/// An orientation estimator over a whole calibrated log: q_ES at every IMU timestamp (q_k
/// after gyro sample k), with whatever bias and flag columns the method produces.
using LogEstimator = std::function<Trajectory(const ImuLog& calibrated_log)>;

/// The method name of the batch smoother.
inline constexpr char kSmootherMethod[] = "smoother";

/// Every method MakeEstimator accepts: "smoother", then the names of filters::FilterMethods()
/// in order.
const std::vector<std::string>& EstimatorMethods();
/// The default set for comparisons: "smoother", then the 9-axis filters
/// (filters::NineAxisFilterMethods()).
const std::vector<std::string>& NineAxisEstimatorMethods();

/// The estimator for `method` with a params JSON object (null or {} = defaults):
///   "smoother"       smoother::Smooth with the SmootherParams tree read from params;
///   a filter name    filters::RunFilter with FilterConfigFromJson(method, params)
///                    (eval/filter_config.h).
/// The params are checked here, eagerly, so a typo fails before any data is processed.
/// Throws mimu::Error on an unknown method (listing the known ones) or bad params.
LogEstimator MakeEstimator(const std::string& method, const nlohmann::json& params = {});

}  // namespace mimu::eval

#endif  // MIMU_EVAL_ESTIMATORS_H_
