#include "filters/iecf.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>

#include "filters/filter_common.h"
#include "filters/quat_math.h"

namespace mimu::filters {

IecfFilter::IecfFilter(const IecfParams& params, double dt) : FilterBase(params, dt) {
  ramp_step_ = params_.initialisation_period_s > 0.0
                   ? (params_.initial_gain - params_.gain) * dt / params_.initialisation_period_s
                   : params_.initial_gain;
  gain_ = params_.gain;
}

void IecfFilter::Initialize(const Vec3& acc, const Vec3* mag) {
  q_ = QuatFromAccMag(acc, mag);
  gain_ = std::max(params_.initial_gain, params_.gain);
  initialized_ = true;
}

void IecfFilter::Initialize(const Quat& q_es) {
  q_ = q_es.normalized();
  gain_ = params_.gain;
  initialized_ = true;
}

void IecfFilter::Update(const Vec3& gyr, const Vec3& acc, const Vec3* mag) {
  if (!initialized_) {
    Initialize(acc, mag);
    return;
  }
  const Vec3 omega = bias_lowpass_.Update(gyr);
  q_ = internal::GyroStep(q_, omega, dt_);
  const Vec3 up = internal::UpInSensor(q_);
  Vec3 error = Vec3::Zero();

  diag_.acc_rejected = false;
  const double acc_norm = acc.norm();
  bool acc_ok = acc_norm > 0.0;
  if (acc_ok && internal::AccRejected(acc_norm, params_.acc_rejection_threshold)) {
    diag_.acc_rejected = true;
    acc_ok = false;
  }
  const Vec3 acc_unit = acc_ok ? Vec3(acc / acc_norm) : up;
  if (acc_ok) error += acc_unit.cross(up);  // e_a

  diag_.mag_rejected = false;
  if (params_.use_magnetometer && mag != nullptr && mag->squaredNorm() > 0.0) {
    mag_reference_.Add(*mag, acc);
    if (mag_rejection_.Reject(*mag, up, mag_reference_)) {
      diag_.mag_rejected = true;
    } else {
      const Vec3 east_raw = mag->cross(params_.east_from_estimated_gravity ? up : acc_unit);
      const double n = east_raw.norm();
      if (n > 0.0) error += (east_raw / n).cross(internal::EastInSensor(q_));  // e_m
    }
  }

  q_ = internal::SmallRotationStep(q_, (gain_ * dt_) * error);
  if (gain_ > params_.gain) gain_ = std::max(params_.gain, gain_ - ramp_step_);
  diag_.gyr_bias = bias_lowpass_.bias();
}

}  // namespace mimu::filters
