#include "eval/filter_config.h"

#include <variant>

namespace mimu::eval {

const io::Choices<filters::FilterPreset>& FilterPresetChoices() {
  static const io::Choices<filters::FilterPreset> kChoices = {
      {"paper", filters::FilterPreset::kPaper}, {"broad", filters::FilterPreset::kBroad}};
  return kChoices;
}

filters::FilterConfig FilterConfigFromJson(const std::string& method,
                                           const nlohmann::json& params) {
  const filters::FilterMethod m = filters::ParseFilterMethod(method);
  io::ParamsReader r(params, "filter '" + method + "' params");
  filters::FilterPreset preset = filters::FilterPreset::kPaper;
  r.OneOf("preset", FilterPresetChoices(), &preset);  // first: the other keys override it
  filters::FilterConfig config = filters::DefaultFilterConfig(m, preset);
  r("init_average_s", &config.init_average_s, io::AtLeast(0.0));
  std::visit([&r](auto& p) { p.Visit(r); }, config.params);
  r.Finish();
  return config;
}

nlohmann::json FilterConfigToJson(const filters::FilterConfig& config) {
  nlohmann::json j = std::visit([](const auto& p) { return io::WriteParams(p); }, config.params);
  j["init_average_s"] = config.init_average_s;
  return j;
}

}  // namespace mimu::eval
