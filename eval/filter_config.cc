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
  FilterEdgeParams edge;
  edge.Visit(r);  // first: the preset picks the defaults the other keys override
  filters::FilterConfig config = filters::DefaultFilterConfig(m, edge.preset);
  config.init_average_s = edge.init_average_s;
  std::visit([&r](auto& p) { p.Visit(r); }, config.params);
  r.Finish();
  return config;
}

std::vector<io::ParamDoc> DescribeFilterParams(filters::FilterMethod method,
                                               filters::FilterPreset preset) {
  FilterEdgeParams edge;
  edge.preset = preset;
  std::vector<io::ParamDoc> rows = io::DescribeParams(edge);
  const filters::FilterConfig config = filters::DefaultFilterConfig(method, preset);
  const std::vector<io::ParamDoc> fields =
      std::visit([](const auto& p) { return io::DescribeParams(p); }, config.params);
  rows.insert(rows.end(), fields.begin(), fields.end());
  return rows;
}

nlohmann::json FilterConfigToJson(const filters::FilterConfig& config) {
  nlohmann::json j = std::visit([](const auto& p) { return io::WriteParams(p); }, config.params);
  FilterEdgeParams edge;
  edge.init_average_s = config.init_average_s;
  j.update(io::WriteParams(edge));
  j.erase("preset");  // every value is written, so no preset is needed to read it back
  return j;
}

}  // namespace mimu::eval
