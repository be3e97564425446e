// The smoother's enum names and in-code validation; the field lists are in params.h.
#include "smoother/params.h"

namespace mimu::smoother {

const io::Choices<MagMode>& MagModeChoices() {
  static const io::Choices<MagMode> kModes = {
      {"off", MagMode::kOff}, {"full", MagMode::kFull}, {"heading", MagMode::kHeadingOnly}};
  return kModes;
}

const io::Choices<ReferenceSource>& ReferenceSourceChoices() {
  static const io::Choices<ReferenceSource> kSources = {{"window", ReferenceSource::kWindow},
                                                        {"auto", ReferenceSource::kAuto}};
  return kSources;
}

const io::Choices<HardIronPolicy>& HardIronPolicyChoices() {
  static const io::Choices<HardIronPolicy> kPolicies = {
      {"off", HardIronPolicy::kOff},
      {"estimate", HardIronPolicy::kEstimate},
      {"auto_sphere", HardIronPolicy::kAutoSphere},
      {"auto_coverage", HardIronPolicy::kAutoCoverage}};
  return kPolicies;
}

const io::Choices<filters::FilterMethod>& InitFilterChoices() {
  static const io::Choices<filters::FilterMethod> kMethods = [] {
    io::Choices<filters::FilterMethod> c;
    for (filters::FilterMethod m : filters::FilterMethods()) {
      c.emplace_back(filters::FilterMethodName(m), m);
    }
    return c;
  }();
  return kMethods;
}

void SmootherParams::Validate(const std::string& source) const {
  io::CheckParams(*this, source + ": smoother params");
}

}  // namespace mimu::smoother
