#include "filters/bias_lowpass.h"

#include <glog/logging.h>

#include <cmath>

namespace mimu::filters {

GyroBiasLowpass::GyroBiasLowpass(const GyroBiasLowpassParams& params, double dt)
    : params_(params), bias_(params.initial_bias_rad_s) {
  CHECK_GT(dt, 0.0);
  alpha_ = 1.0 - std::exp(-2.0 * kPi * params_.cutoff_hz * dt);
  rest_threshold_rad_s_ = params_.rest_threshold_dps * kDegToRad;
  // f_b > t_b holds once more than t_b / Δt samples have been steady.
  min_rest_samples_ = static_cast<int>(std::floor(params_.min_rest_s / dt + 1e-9));
}

}  // namespace mimu::filters
