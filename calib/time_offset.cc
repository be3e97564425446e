#include "calib/time_offset.h"

#include <cmath>
#include <sstream>

#include "core/error.h"

namespace mimu::calib {

BodyAlignmentParams ReferenceLagParams() {
  BodyAlignmentParams p;
  p.max_offset_s = 1.0;
  return p;
}

TimeOffsetEstimate EstimateTimeOffset(const ImuLog& imu, const Trajectory& reference,
                                      const VecX& mask, const BodyAlignmentParams& params) {
  io::CheckParams(params, "time offset params");
  imu.Validate("time offset: IMU log");
  reference.Validate("time offset: reference");
  const int n = imu.size();
  if (reference.size() != n) {
    std::ostringstream msg;
    msg << "time offset: the reference has " << reference.size() << " samples, the IMU log " << n
        << " (resample the reference onto the IMU's timestamps first)";
    throw Error(msg.str());
  }
  if (mask.size() != 0 && mask.size() != n) {
    throw Error("time offset: the mask has " + std::to_string(mask.size()) +
                " samples, the IMU log " + std::to_string(n));
  }
  for (int k = 0; k < n; ++k) {
    if (std::abs(reference.t[k] - imu.t[k]) > 1e-6) {
      std::ostringstream msg;
      msg << "time offset: reference sample " << k << " is at t = " << reference.t[k]
          << " s, the IMU's at " << imu.t[k]
          << " s (the reference must be on the IMU's timestamps)";
      throw Error(msg.str());
    }
  }
  TimeOffsetEstimate est;
  try {
    est.body = AlignBody(imu, reference, params, mask);
  } catch (const Error& e) {
    est.why = e.what();
    return est;
  }
  est.estimated = true;
  est.samples = est.body.frames;
  est.offset_s = -est.body.time_offset_s;
  est.offset_samples = est.offset_s / imu.MeanDt();
  return est;
}

}  // namespace mimu::calib
