// The JSON edge of the online filters: a method name and a params JSON object in, a typed
// filters::FilterConfig out (and back), so that filters/ itself takes typed structs only.
//
// A filter's params object (`mimu filter --params`, `mimu evaluate`, bench/filters):
//   "preset"          "paper" (default: the paper's Table 1) or "broad" (tuned on BROAD); read
//                     first, it picks the defaults the other keys override
//   "init_average_s"  RunFilter's initial averaging window, s (>= 0), default 1
//   every other key   a field of the method's Params struct, as its Visit() list names it
//                     (gda.h, iecf.h, dlkf.h, ekf.h, mahony.h; sub-objects "bias_lowpass",
//                     "mag_reference", "mag_rejection")
// Unknown keys, wrong types and out-of-range values are errors naming the key path, e.g.
// "filter 'gda' params.bias_lowpass: unknown key 'cutof_hz'".
#ifndef MIMU_EVAL_FILTER_CONFIG_H_
#define MIMU_EVAL_FILTER_CONFIG_H_

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/params_json.h"
#include "filters/filter.h"

namespace mimu::eval {

/// The JSON names of the presets: "paper", "broad".
const io::Choices<filters::FilterPreset>& FilterPresetChoices();

/// The keys of a filter's params object beside its Params struct's, as a field list: read
/// first, since the preset picks the defaults the other keys override.
struct FilterEdgeParams {
  filters::FilterPreset preset = filters::FilterPreset::kPaper;
  double init_average_s = filters::FilterConfig().init_average_s;

  template <class V>
  void Visit(V& v) {
    v.OneOf("preset", FilterPresetChoices(), &preset);
    v("init_average_s", &init_average_s, io::AtLeast(0.0));
  }
};

/// Every key of filter `method`'s params object with its default and range on `preset`'s
/// defaults: the edge keys, then the Params struct's.
std::vector<io::ParamDoc> DescribeFilterParams(filters::FilterMethod method,
                                               filters::FilterPreset preset);

/// The config of filter `method` (a filters::FilterMethodName) from its params object (null or
/// {} = the paper's defaults). Throws mimu::Error on an unknown method (listing the known ones)
/// or bad params (naming "filter '<method>' params" and the key path).
filters::FilterConfig FilterConfigFromJson(const std::string& method, const nlohmann::json& params);

/// The effective params of `config`: every field of its Params struct and "init_average_s" (no
/// "preset", since every value is written). FilterConfigFromJson with the method's name reads
/// it back to the same config.
nlohmann::json FilterConfigToJson(const filters::FilterConfig& config);

}  // namespace mimu::eval

#endif  // MIMU_EVAL_FILTER_CONFIG_H_
