// The common base of the paper's filters (gda, iecf/iecf6, dlkf, ekf, mahony): the parts each
// of them owns besides its own state, written once.
#ifndef MIMU_FILTERS_FILTER_BASE_H_
#define MIMU_FILTERS_FILTER_BASE_H_

#include <glog/logging.h>

#include "core/params.h"
#include "filters/bias_lowpass.h"
#include "filters/mag_rejection.h"
#include "filters/orientation_filter.h"

namespace mimu::filters {
namespace internal {

/// Smallest accepted measurement or initial standard deviation in a Kalman filter's params
/// (they are squared and inverted), in the σ's own unit.
inline constexpr double kMinSigma = 1e-9;

/// The part of every filter's Params field list (Visit(), core/params_json.h) that they share,
/// visited after the method's own keys: "acc_rejection_threshold" (>= 0) and the sub-objects
/// "bias_lowpass", "mag_reference" and "mag_rejection". P has the four members of those names.
template <class V, class P>
void VisitSharedParams(V& v, P* p) {
  v("acc_rejection_threshold", &p->acc_rejection_threshold, io::AtLeast(0.0));
  v.Section("bias_lowpass", &p->bias_lowpass);
  v.Section("mag_reference", &p->mag_reference);
  v.Section("mag_rejection", &p->mag_rejection);
}

}  // namespace internal

/// P is the filter's Params struct, with the members bias_lowpass, mag_reference and
/// mag_rejection: the gyro-bias low-pass (Fan et al. 2018, Sec. 2.4), the magnetic reference
/// and the threshold rejection (Sec. 2.3, Eq. 9–10) that every filter runs with its own
/// correction step. dt is the sample time, s (> 0).
template <class P>
class FilterBase : public OrientationFilter {
 public:
  const FilterDiagnostics& diagnostics() const override { return diag_; }
  const P& params() const { return params_; }

 protected:
  FilterBase(const P& params, double dt)
      : params_(params),
        dt_(dt),
        bias_lowpass_(params.bias_lowpass, dt),
        mag_reference_(params.mag_reference, dt),
        mag_rejection_(params.mag_rejection, dt) {
    CHECK_GT(dt, 0.0);
    diag_.gyr_bias = bias_lowpass_.bias();
  }

  P params_;
  double dt_;
  GyroBiasLowpass bias_lowpass_;
  MagReference mag_reference_;
  MagRejection mag_rejection_;
  FilterDiagnostics diag_;
};

}  // namespace mimu::filters

#endif  // MIMU_FILTERS_FILTER_BASE_H_
