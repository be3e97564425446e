// The gyro scale fit (gyro_scale.h); the only translation unit with its Ceres residual.
#include "calib/gyro_scale.h"

#include <ceres/ceres.h>

#include <cmath>
#include <vector>

#include "calib/static_intervals.h"
#include "core/conventions.h"

namespace mimu::calib {
namespace {

/// Up-direction residual of one rotation between static poses: u_after − ΔR(S)ᵀ u_before,
/// ΔR(S) = Π_k Exp(S ω_k Δt_k) with ω_k the bias-corrected raw gyro. One block: S (9, rows).
struct RotationResidual {
  RotationResidual(std::vector<Vec3> w_dt, const Vec3& u0, const Vec3& u1)
      : w_dt_(std::move(w_dt)), u0_(u0), u1_(u1) {}
  template <class T>
  bool operator()(const T* s, T* r) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 3, Eigen::RowMajor>> S(s);
    Eigen::Quaternion<T> q(T(1), T(0), T(0), T(0));
    for (const Vec3& wd : w_dt_) {
      const Eigen::Matrix<T, 3, 1> th = S * wd.cast<T>();
      const T a2 = th.squaredNorm();
      Eigen::Quaternion<T> dq;
      if (a2 < T(1e-16)) {
        dq = Eigen::Quaternion<T>(T(1), th.x() / T(2), th.y() / T(2), th.z() / T(2));
      } else {
        const T a = sqrt(a2);
        const T k = sin(a / T(2)) / a;
        dq = Eigen::Quaternion<T>(cos(a / T(2)), k * th.x(), k * th.y(), k * th.z());
      }
      q = q * dq;
    }
    const Eigen::Matrix<T, 3, 1> pred = q.conjugate() * u0_.cast<T>();
    for (int i = 0; i < 3; ++i) r[i] = T(u1_(i)) - pred(i);
    return true;
  }
  const std::vector<Vec3> w_dt_;
  const Vec3 u0_, u1_;
};

double AngleDeg(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * kRadToDeg;
}

}  // namespace

GyroScaleFit FitGyroScale(const ImuLog& raw, const MatX3& acc, const Vec3& bias,
                          const StaticPoseParams& static_poses, const GyroScaleParams& p) {
  io::CheckParams(p, "gyroscope scale params");
  GyroScaleFit fit;
  if (raw.size() < 2) {
    fit.why_not = "too few samples";
    return fit;
  }
  std::vector<SampleInterval> poses;
  std::vector<Vec3> up;
  for (const StaticInterval& iv : TrimmedStaticIntervals(raw, static_poses)) {
    const SampleInterval& s = iv.trimmed;
    poses.push_back(iv.full);
    up.push_back(acc.middleRows(s.begin, s.size()).colwise().mean().transpose().normalized());
  }
  ceres::Problem problem;
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> S =
      Eigen::Matrix<double, 3, 3, Eigen::RowMajor>::Identity();
  std::vector<RotationResidual*> pairs;
  for (size_t i = 0; i + 1 < poses.size(); ++i) {
    if (AngleDeg(up[i], up[i + 1]) < p.min_turn_deg) continue;
    // From the middle of pose i to the middle of pose i + 1 (at rest, so the up directions of
    // the whole intervals hold there).
    const int k0 = (poses[i].begin + poses[i].end) / 2;
    const int k1 = (poses[i + 1].begin + poses[i + 1].end) / 2;
    std::vector<Vec3> w_dt;
    for (int k = k0 + 1; k <= k1; ++k) {
      w_dt.push_back((raw.gyr.row(k).transpose() - bias) * (raw.t[k] - raw.t[k - 1]));
    }
    auto* res = new RotationResidual(w_dt, up[i], up[i + 1]);
    pairs.push_back(res);
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RotationResidual, 3, 9>(res), nullptr,
                             S.data());
  }
  fit.rotations = static_cast<int>(pairs.size());
  if (fit.rotations < p.min_rotations) {
    fit.why_not = std::to_string(fit.rotations) + " rotations between static poses, " +
                  std::to_string(p.min_rotations) + " needed";
    return fit;
  }
  const auto rms = [&](const double* s) {
    double ss = 0.0;
    for (const RotationResidual* r : pairs) {
      double e[3];
      (*r)(s, e);
      const Vec3 u1 = r->u1_;
      const Vec3 pred = u1 - Vec3(e[0], e[1], e[2]);
      ss += std::pow(AngleDeg(u1, pred), 2);
    }
    return std::sqrt(ss / pairs.size());
  };
  fit.rms_before_deg = rms(S.data());
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = p.max_iterations;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    fit.why_not = "the fit did not converge (" + summary.message + ")";
    return fit;
  }
  if (summary.termination_type == ceres::NO_CONVERGENCE) {
    fit.why_not = "the fit did not converge in " + std::to_string(p.max_iterations) +
                  " iterations (gyroscope_scale.max_iterations)";
    return fit;
  }
  fit.rms_after_deg = rms(S.data());
  fit.scale = S;
  fit.ok = true;
  return fit;
}

}  // namespace mimu::calib
