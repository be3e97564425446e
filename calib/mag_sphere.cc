#include "calib/mag_sphere.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "core/conventions.h"
#include "core/error.h"
#include "core/signal.h"

namespace mimu::calib {
namespace {

/// Algebraic start over the kept points: |m|² = 2 m·c + d, least squares in (c, d).
bool AlgebraicFit(const std::vector<Vec3>& pts, const std::vector<bool>& keep, Vec3* c, double* r) {
  Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
  Eigen::Vector4d rhs = Eigen::Vector4d::Zero();
  for (size_t i = 0; i < pts.size(); ++i) {
    if (!keep[i]) continue;
    const Eigen::Vector4d row(2.0 * pts[i].x(), 2.0 * pts[i].y(), 2.0 * pts[i].z(), 1.0);
    A += row * row.transpose();
    rhs += row * pts[i].squaredNorm();
  }
  const Eigen::LDLT<Eigen::Matrix4d> ldlt(A);
  if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-12)) return false;
  const Eigen::Vector4d x = ldlt.solve(rhs);
  *c = x.head<3>();
  const double r2 = x[3] + c->squaredNorm();
  if (!(r2 > 0.0)) return false;
  *r = std::sqrt(r2);
  return true;
}

/// Gauss-Newton on e_i = |m_i − c| − r over the kept points.
bool GeometricFit(const std::vector<Vec3>& pts, const std::vector<bool>& keep, Vec3* c, double* r) {
  for (int it = 0; it < 20; ++it) {
    Eigen::Matrix4d H = Eigen::Matrix4d::Zero();
    Eigen::Vector4d g = Eigen::Vector4d::Zero();
    for (size_t i = 0; i < pts.size(); ++i) {
      if (!keep[i]) continue;
      const Vec3 d = pts[i] - *c;
      const double len = d.norm();
      if (!(len > 0.0)) continue;
      // de/dc = −d/|d|, de/dr = −1.
      Eigen::Vector4d J;
      J << -d / len, -1.0;
      const double e = len - *r;
      H += J * J.transpose();
      g += J * e;
    }
    const Eigen::LDLT<Eigen::Matrix4d> ldlt(H);
    if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-12)) return false;
    const Eigen::Vector4d step = -ldlt.solve(g);
    *c += step.head<3>();
    *r += step[3];
    if (!std::isfinite(*r) || !(*r > 0.0)) return false;
    if (step.norm() < 1e-10 * (1.0 + *r)) break;
  }
  return true;
}

/// One trimming round of the sphere fits: keeps the finite readings within the round's
/// tolerance (p.trim_rel · r, tightening with the round) of the shell |m − c| = r; returns true
/// when the kept set is unchanged and at least three rounds have run.
bool TrimToShell(const std::vector<Vec3>& points, const Vec3& c, double r, int round,
                 const SphereFitParams& p, std::vector<bool>* keep) {
  const double tol = p.trim_rel * r * TrimmingScale(round);
  std::vector<bool> next(points.size(), false);
  for (size_t i = 0; i < points.size(); ++i)
    next[i] = points[i].allFinite() && std::abs((points[i] - c).norm() - r) <= tol;
  const bool unchanged = next == *keep && round >= 2;
  *keep = std::move(next);
  return unchanged;
}

/// Unit directions from the centre `c` of the kept readings, and their summed squared
/// residuals to the shell |m − c| = r (readings at the centre skipped).
std::vector<Vec3> ShellDirections(const std::vector<Vec3>& points, const std::vector<bool>& keep,
                                  const Vec3& c, double r, double* ss) {
  std::vector<Vec3> dirs;
  *ss = 0.0;
  for (size_t i = 0; i < points.size(); ++i) {
    if (!keep[i]) continue;
    const Vec3 d = points[i] - c;
    const double len = d.norm();
    if (!(len > 0.0)) continue;
    dirs.push_back(d / len);
    *ss += (len - r) * (len - r);
  }
  return dirs;
}

}  // namespace

double DirectionCoverage(const std::vector<Vec3>& u) {
  if (u.size() < 2) return 0.0;
  Mat3 scatter = Mat3::Zero();
  Vec3 mean = Vec3::Zero();
  for (const Vec3& v : u) {
    scatter += v * v.transpose();
    mean += v;
  }
  const double n = static_cast<double>(u.size());
  mean /= n;
  const Mat3 cov = scatter / n - mean * mean.transpose();
  return Eigen::SelfAdjointEigenSolver<Mat3>(cov).eigenvalues()(0);
}

SphereFit FitSphere(const std::vector<Vec3>& points, const SphereFitParams& p) {
  SphereFit fit;
  std::vector<bool> keep(points.size());
  for (size_t i = 0; i < points.size(); ++i) keep[i] = points[i].allFinite();
  Vec3 c;
  double r = 0.0;
  if (!AlgebraicFit(points, keep, &c, &r)) return fit;
  // The tolerance tightens from 4x to 1x trim_rel, so that a fit first pulled by disturbed
  // readings does not trim good ones.
  bool converged = false;
  for (int round = 0; round < 12 && !converged; ++round) {
    if (!GeometricFit(points, keep, &c, &r)) return fit;
    converged = TrimToShell(points, c, r, round, p, &keep);
  }
  // Without convergence the last kept set has not been fitted yet.
  if (!converged && !GeometricFit(points, keep, &c, &r)) return fit;
  // Directions from the centre: readings on one circle (rotation about a single axis) have
  // zero variance along that axis, where the centre is not determined.
  double ss = 0.0;
  const std::vector<Vec3> dirs = ShellDirections(points, keep, c, r, &ss);
  const int kept = static_cast<int>(dirs.size());
  fit.center = c;
  fit.radius = r;
  fit.kept = kept;
  if (kept == 0) return fit;
  fit.rms_residual = std::sqrt(ss / kept);
  fit.coverage = DirectionCoverage(dirs);
  std::vector<double> norms;
  for (const Vec3& q : points)
    if (q.allFinite()) norms.push_back(q.norm());
  const int finite = static_cast<int>(norms.size());
  fit.finite = finite;
  if (finite > 0) {
    const double r0 = Median(norms);
    for (double v : norms) fit.kept_at_zero += std::abs(v - r0) <= p.trim_rel * r0 ? 1 : 0;
  }
  fit.ok = kept >= p.min_points && kept >= p.min_kept_fraction * finite &&
           fit.coverage >= p.min_coverage;
  return fit;
}

SphereFit FitSphereKnownRadius(const std::vector<Vec3>& points, double radius, const Vec3& start,
                               const SphereFitParams& p, Vec3* center_std) {
  SphereFit fit;
  fit.radius = radius;
  Vec3 c = start;
  std::vector<bool> keep(points.size());
  for (size_t i = 0; i < points.size(); ++i) keep[i] = points[i].allFinite();
  fit.finite = static_cast<int>(std::count(keep.begin(), keep.end(), true));
  if (!(radius > 0.0) || !start.allFinite()) return fit;
  Mat3 H = Mat3::Zero();
  bool converged = false;
  for (int round = 0; round < 12 && !converged; ++round) {
    // Gauss-Newton on e_i = |m_i − c| − radius, de/dc = −d/|d|.
    for (int it = 0; it < 20; ++it) {
      H.setZero();
      Vec3 g = Vec3::Zero();
      for (size_t i = 0; i < points.size(); ++i) {
        if (!keep[i]) continue;
        const Vec3 d = points[i] - c;
        const double len = d.norm();
        if (!(len > 0.0)) continue;
        const Vec3 J = -d / len;
        H += J * J.transpose();
        g += J * (len - radius);
      }
      const Eigen::LDLT<Mat3> ldlt(H);
      if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-12)) return fit;
      const Vec3 step = -ldlt.solve(g);
      c += step;
      if (!c.allFinite()) return fit;
      if (step.norm() < 1e-10 * (1.0 + radius)) break;
    }
    converged = TrimToShell(points, c, radius, round, p, &keep);
  }
  double ss = 0.0;
  const std::vector<Vec3> dirs = ShellDirections(points, keep, c, radius, &ss);
  H.setZero();
  for (const Vec3& u : dirs) H += u * u.transpose();
  fit.center = c;
  fit.kept = static_cast<int>(dirs.size());
  if (fit.kept == 0) return fit;
  fit.rms_residual = std::sqrt(ss / fit.kept);
  fit.coverage = DirectionCoverage(dirs);
  const Eigen::SelfAdjointEigenSolver<Mat3> es(H);
  if (!(es.eigenvalues()(0) > 1e-12 * es.eigenvalues()(2))) return fit;
  const double var = ss / std::max(1, fit.kept - 3);
  if (center_std != nullptr) *center_std = (var * H.inverse()).diagonal().cwiseSqrt();
  fit.ok =
      fit.kept >= p.min_points && fit.kept >= p.min_kept_fraction * static_cast<double>(fit.finite);
  return fit;
}

OrientedHardIronFit FitHardIronWithOrientation(const std::vector<Quat>& q_ES,
                                               const std::vector<Vec3>& mag) {
  if (q_ES.size() != mag.size()) {
    throw Error("FitHardIronWithOrientation: " + std::to_string(q_ES.size()) +
                " orientations but " + std::to_string(mag.size()) + " readings");
  }
  // Normal equations of [R_kᵀ  I] [h_E; b] = m_k.
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  Mat6 A = Mat6::Zero();
  Vec6 rhs = Vec6::Zero();
  std::vector<Mat3> Rt(q_ES.size());
  std::vector<bool> use(q_ES.size(), false);
  OrientedHardIronFit fit;
  for (size_t k = 0; k < q_ES.size(); ++k) {
    if (!mag[k].allFinite() || !q_ES[k].coeffs().allFinite()) continue;
    const double norm = q_ES[k].norm();
    if (std::abs(norm - 1.0) > 1e-3) {
      throw Error("FitHardIronWithOrientation: orientation " + std::to_string(k) +
                  " is not a unit quaternion (norm " + std::to_string(norm) + ")");
    }
    use[k] = true;
    Rt[k] = QuatToMatrix(q_ES[k].normalized()).transpose();
    Eigen::Matrix<double, 3, 6> J;
    J << Rt[k], Mat3::Identity();
    A += J.transpose() * J;
    rhs += J.transpose() * mag[k];
    ++fit.used;
  }
  if (fit.used < 10) return fit;
  const Eigen::SelfAdjointEigenSolver<Mat6> eig(A);
  fit.conditioning = eig.eigenvalues()[0] / eig.eigenvalues()[5];
  if (!(fit.conditioning >= kMinOrientedConditioning)) return fit;
  const Mat6 A_inv = eig.eigenvectors() * eig.eigenvalues().cwiseInverse().asDiagonal() *
                     eig.eigenvectors().transpose();
  const Vec6 x = A_inv * rhs;
  fit.field_earth = x.head<3>();
  fit.hard_iron = x.tail<3>();
  double ss = 0.0;
  for (size_t k = 0; k < q_ES.size(); ++k) {
    if (use[k]) ss += (mag[k] - Rt[k] * fit.field_earth - fit.hard_iron).squaredNorm();
  }
  // Residual variance per component with 6 unknowns taken out, through the inverse normal
  // matrix to the offset's standard error.
  const double s2 = ss / std::max(1, 3 * fit.used - 6);
  fit.hard_iron_std = (s2 * A_inv.diagonal().tail<3>()).cwiseSqrt();
  fit.rms_residual = std::sqrt(ss / fit.used);
  fit.ok = true;
  return fit;
}

}  // namespace mimu::calib
