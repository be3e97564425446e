#include "eval/estimators.h"

#include <algorithm>

#include "core/error.h"
#include "filters/filter.h"
#include "core/params_json.h"
#include "smoother/smoother.h"

namespace mimu::eval {
namespace {

/// Sample time used only to validate filter params before a log is seen, s.
constexpr double kValidationDt_s = 0.01;

std::vector<std::string> WithSmoother(const std::vector<std::string>& filters) {
  std::vector<std::string> out = {kSmootherMethod};
  out.insert(out.end(), filters.begin(), filters.end());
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
  const auto& filters = filters::FilterMethods();
  if (std::find(filters.begin(), filters.end(), method) == filters.end()) {
    throw Error("unknown method '" + method + "' (known: " + JoinNames(EstimatorMethods()) + ")");
  }
  const nlohmann::json p = params.is_null() ? nlohmann::json::object() : params;
  filters::MakeFilter(method, kValidationDt_s, p);  // throws on bad keys or values
  return [method, p](const ImuLog& log) { return filters::RunFilter(method, log, p); };
}

}  // namespace mimu::eval
