// Internal helper of mimu_filters: the accelerometer rejection test every filter shares
// (Params::acc_rejection_threshold of gda.h, iecf.h, dlkf.h, ekf.h, mahony.h). Not part of the
// public API; the shared params fields are visited by internal::VisitSharedParams
// (filter_base.h).
#ifndef MIMU_FILTERS_FILTER_COMMON_H_
#define MIMU_FILTERS_FILTER_COMMON_H_

#include <cmath>

#include "core/conventions.h"

namespace mimu::filters::internal {

/// The accelerometer rejection of every filter (Params::acc_rejection_threshold): a sample of
/// norm acc_norm > 0 is not used as the inclination reference when | |a|/g − 1 | > threshold;
/// threshold <= 0 never rejects.
inline bool AccRejected(double acc_norm, double threshold) {
  return threshold > 0.0 && std::abs(acc_norm / kGravity - 1.0) > threshold;
}

}  // namespace mimu::filters::internal

#endif  // MIMU_FILTERS_FILTER_COMMON_H_
