#include "filters/mag_rejection.h"

#include <glog/logging.h>

namespace mimu::filters {

MagReference::MagReference(const MagReferenceParams& params, double dt) : params_(params), dt_(dt) {
  CHECK_GT(dt, 0.0);
  given_magnitude_ = params_.field_magnitude.has_value();
  given_dip_ = params_.dip_deg.has_value();
  if (given_magnitude_) magnitude_ = *params_.field_magnitude;
  if (given_dip_) dip_ = *params_.dip_deg * kDegToRad;
  frozen_ = given_magnitude_ && given_dip_;
}

MagRejection::MagRejection(const MagRejectionParams& params, double dt) : params_(params), dt_(dt) {
  CHECK_GT(dt, 0.0);
  dip_threshold_rad_ = params_.dip_threshold_deg * kDegToRad;
}

}  // namespace mimu::filters
