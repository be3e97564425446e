#include "calib/acc_static.h"

#include <cmath>
#include <vector>

#include "calib/mag_ellipsoid.h"
#include "calib/mag_sphere.h"
#include "calib/static_intervals.h"
#include "core/conventions.h"

namespace mimu::calib {

AccStaticFit FitAccelerometerStatic(const ImuLog& raw, const StaticPoseParams& poses,
                                    const AccStaticParams& p) {
  io::CheckParams(p, "accelerometer params");
  AccStaticFit fit;
  std::vector<Vec3> means, dirs;
  for (const StaticInterval& iv : TrimmedStaticIntervals(raw, poses)) {
    const SampleInterval& s = iv.trimmed;
    const Vec3 m = raw.acc.middleRows(s.begin, s.size()).colwise().mean().transpose();
    means.push_back(m);
    dirs.push_back(m.normalized());
  }
  fit.poses = static_cast<int>(means.size());
  fit.coverage = DirectionCoverage(dirs);
  if (fit.poses < p.min_poses) {
    fit.why_not =
        std::to_string(fit.poses) + " static poses, " + std::to_string(p.min_poses) + " needed";
    return fit;
  }
  if (fit.coverage < p.min_coverage) {
    fit.why_not = "static poses cover too little of the sphere (" + std::to_string(fit.coverage) +
                  ", " + std::to_string(p.min_coverage) + " needed)";
    return fit;
  }
  Vec3 b;
  Mat3 A;
  double F = 0.0;
  if (!FitEllipsoidAlgebraic(means, &b, &A, &F)) {
    fit.why_not = "no ellipsoid fits the static poses";
    return fit;
  }
  fit.bias = b;
  fit.scale = A * (kGravity / F);
  double s0 = 0.0, s1 = 0.0;
  for (const Vec3& m : means) {
    s0 += std::pow(m.norm() - kGravity, 2);
    s1 += std::pow((fit.scale * (m - b)).norm() - kGravity, 2);
  }
  fit.rms_before = std::sqrt(s0 / fit.poses);
  fit.rms_after = std::sqrt(s1 / fit.poses);
  fit.ok = true;
  return fit;
}

}  // namespace mimu::calib
