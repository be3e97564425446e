#include "eval/estimators.h"

#include "core/error.h"
#include "core/params_json.h"
#include "eval/filter_config.h"
#include "filters/filter.h"
#include "smoother/smoother.h"

namespace mimu::eval {
namespace {

std::vector<std::string> WithSmoother(const std::vector<filters::FilterMethod>& methods) {
  std::vector<std::string> out = {kSmootherMethod};
  for (const std::string& name : filters::FilterMethodNames(methods)) out.push_back(name);
  return out;
}

std::string JoinNames(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

}  // namespace

const std::vector<std::string>& EstimatorMethods() {
  static const std::vector<std::string> methods = WithSmoother(filters::FilterMethods());
  return methods;
}

const std::vector<std::string>& NineAxisEstimatorMethods() {
  static const std::vector<std::string> methods = WithSmoother(filters::NineAxisFilterMethods());
  return methods;
}

LogEstimator MakeEstimator(const std::string& method, const nlohmann::json& params) {
  if (method == kSmootherMethod) {
    const auto p = io::ParamsFromJson<smoother::SmootherParams>(params, "smoother params");
    return [p](const ImuLog& log) { return smoother::Smooth(log, p).trajectory; };
  }
  if (!filters::FindFilterMethod(method)) {
    throw Error("unknown method '" + method + "' (known: " + JoinNames(EstimatorMethods()) + ")");
  }
  // Read here, eagerly: throws on bad keys or values before any log is seen.
  const filters::FilterConfig config = FilterConfigFromJson(method, params);
  return [config](const ImuLog& log) { return filters::RunFilter(config, log); };
}

}  // namespace mimu::eval
