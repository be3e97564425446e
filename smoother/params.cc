// The smoother's enum names and in-code validation; the field lists are in params.h.
#include "smoother/params.h"

namespace mimu::smoother {

const io::Choices<MagMode>& MagModeChoices() {
  static const io::Choices<MagMode> kModes = {
      {"off", MagMode::kOff}, {"full", MagMode::kFull}, {"heading", MagMode::kHeadingOnly}};
  return kModes;
}

const io::Choices<HardIronPolicy>& HardIronPolicyChoices() {
  static const io::Choices<HardIronPolicy> kPolicies = {
      {"off", HardIronPolicy::kOff},
      {"estimate", HardIronPolicy::kEstimate},
      {"auto_sphere", HardIronPolicy::kAutoSphere},
      {"auto_coverage", HardIronPolicy::kAutoCoverage}};
  return kPolicies;
}

void SmootherParams::Validate(const std::string& source) const {
  io::CheckParams(*this, source + ": smoother params");
}

}  // namespace mimu::smoother
