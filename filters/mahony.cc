#include "filters/mahony.h"

#include <glog/logging.h>

#include <cmath>

#include "filters/filter_common.h"
#include "filters/quat_math.h"

namespace mimu::filters {

MahonyFilter::MahonyFilter(const MahonyParams& params, double dt) : FilterBase(params, dt) {}

void MahonyFilter::Initialize(const Vec3& acc, const Vec3* mag) {
  Initialize(QuatFromAccMag(acc, mag));
}

void MahonyFilter::Initialize(const Quat& q_es) {
  q_ = q_es.normalized();
  initialized_ = true;
}

void MahonyFilter::Update(const Vec3& gyr, const Vec3& acc, const Vec3* mag) {
  if (!initialized_) {
    Initialize(acc, mag);
    return;
  }
  const Vec3 omega = bias_lowpass_.Update(gyr);
  // Gyro prediction first so that sample k's acc/mag are compared with q_k, not q_{k−1} (the
  // toolkit's sequence convention; comparing with q_{k−1} lags by one sample's rotation).
  q_ = internal::GyroStep(q_, omega - integral_bias_, dt_);
  const Vec3 up = internal::UpInSensor(q_);
  Vec3 error = Vec3::Zero();  // ω_mes of Mahony 2008, Eq. 32

  diag_.acc_rejected = false;
  const double acc_norm = acc.norm();
  if (acc_norm > 0.0) {
    if (internal::AccRejected(acc_norm, params_.acc_rejection_threshold)) {
      diag_.acc_rejected = true;
    } else {
      error += params_.acc_weight * (acc / acc_norm).cross(up);
    }
  }

  diag_.mag_rejected = false;
  if (mag != nullptr) {
    const double mag_norm = mag->norm();
    if (mag_norm > 0.0) {
      mag_reference_.Add(*mag, acc);
      if (mag_rejection_.Reject(*mag, up, mag_reference_)) {
        diag_.mag_rejected = true;
      } else {
        // Reference with the measurement's own dip, rotated to north: b = [0, |h_xy|, h_z].
        const Vec3 h = internal::Rotate(q_, *mag);
        const Vec3 b(0.0, std::sqrt(h.x() * h.x() + h.y() * h.y()), h.z());
        const Vec3 predicted = q_.conjugate()._transformVector(b);
        error += params_.mag_weight * (*mag).cross(predicted) / (mag_norm * mag_norm);
      }
    }
  }

  if (params_.ki > 0.0) integral_bias_ -= params_.ki * dt_ * error;
  q_ = internal::SmallRotationStep(q_, (params_.kp * dt_) * error);
  diag_.gyr_bias = bias_lowpass_.bias() + integral_bias_;
}

}  // namespace mimu::filters
