#include "calib/gyro_bias.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.h"

namespace mimu::calib {

GyroBiasEstimate EstimateGyroBias(const ImuLog& raw, const StaticPoseParams& params) {
  io::CheckParams(params, "static pose params");
  const StaticDetectionParams& detection = params.detection;
  GyroBiasEstimate est;
  for (const StaticInterval& si : TrimmedStaticIntervals(raw, params)) {
    const SampleInterval& s = si.trimmed;
    GyroBiasInterval iv;
    iv.t_begin = raw.t[s.begin];
    iv.t_end = raw.t[s.end - 1];
    iv.samples = s.size();
    const MatX3 g = raw.gyr.middleRows(s.begin, s.size());
    iv.bias = g.colwise().mean().transpose();
    const Vec3 var = (g.rowwise() - iv.bias.transpose()).colwise().squaredNorm().transpose() /
                     static_cast<double>(s.size() - 1);
    iv.std_error = (var / static_cast<double>(s.size())).cwiseSqrt();
    est.intervals.push_back(iv);
  }
  if (est.intervals.empty()) {
    std::ostringstream os;
    os << "gyroscope bias refused: no static interval (the log never rests for "
       << detection.min_duration_s << " s with the gyro below "
       << detection.gyr_norm_max_rad_s * kRadToDeg << " deg/s, " << 2 * params.edge_trim_s
       << " s longer for the edge trim); pass --no-gyro to skip it";
    throw Error(os.str());
  }
  Vec3 sum = Vec3::Zero(), var_sum = Vec3::Zero();
  for (const GyroBiasInterval& iv : est.intervals) {
    sum += iv.samples * iv.bias;
    var_sum += (static_cast<double>(iv.samples) * iv.std_error).cwiseAbs2();
    est.static_samples += iv.samples;
  }
  const double n = static_cast<double>(est.static_samples);
  est.bias = sum / n;
  est.std_error = var_sum.cwiseSqrt() / n;
  for (const GyroBiasInterval& iv : est.intervals) {
    est.max_deviation_rad_s =
        std::max(est.max_deviation_rad_s, (iv.bias - est.bias).cwiseAbs().maxCoeff());
  }
  if (est.intervals.size() >= 2) {
    double tm = 0.0;
    for (const GyroBiasInterval& iv : est.intervals) tm += 0.5 * (iv.t_begin + iv.t_end);
    tm /= static_cast<double>(est.intervals.size());
    double stt = 0.0;
    Vec3 stb = Vec3::Zero();
    for (const GyroBiasInterval& iv : est.intervals) {
      const double dt = 0.5 * (iv.t_begin + iv.t_end) - tm;
      stt += dt * dt;
      stb += dt * iv.bias;
    }
    if (stt > 0.0) est.drift_rad_s2 = stb / stt;
  }
  return est;
}

}  // namespace mimu::calib
