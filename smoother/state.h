// Internal to smoother/: the optimisation state and the helpers that work on it outside the
// problem builder: per-knot field quantities and segment compensation (disturbance.cc) and
// the per-sample outputs (output.cc). Not part of the public interface (smoother.h).
#ifndef MIMU_SMOOTHER_STATE_H_
#define MIMU_SMOOTHER_STATE_H_

#include <vector>

#include "core/types.h"
#include "smoother/preintegration.h"
#include "smoother/smoother.h"

namespace mimu::smoother::internal {

/// Soft iron as a correction A = I + S of the readings, S symmetric and trace-free in 5 entries
/// s = [S_xx, S_yy, S_xy, S_xz, S_yz], S_zz = −S_xx − S_yy: an isotropic scale is the field
/// magnitude's, which is estimated anyway, and only directions matter for orientation.
template <typename T>
Eigen::Matrix<T, 3, 3> SoftIronCorrection(const T* s) {
  Eigen::Matrix<T, 3, 3> A;
  A << T(1) + s[0], s[2], s[3], s[2], T(1) + s[1], s[4], s[3], s[4], T(1) - s[0] - s[1];
  return A;
}

/// The knot-frame mean of A (m_k − b) over an interval: mean ΔR_k A m_k − D̄ A b =
/// M vec(A) − D̄ A b, with M = KnotInterval::mag_outer_mean and vec(A) row-major.
template <typename T>
Eigen::Matrix<T, 3, 1> SoftIronKnotMean(const Eigen::Matrix<double, 3, 9>& M, const Mat3& D,
                                        const Eigen::Matrix<T, 3, 3>& A,
                                        const Eigen::Matrix<T, 3, 1>& b) {
  Eigen::Matrix<T, 9, 1> vecA;
  for (int j = 0; j < 3; ++j)
    for (int l = 0; l < 3; ++l) vecA[3 * j + l] = A(j, l);
  return M.cast<T>() * vecA - D.cast<T>() * (A * b);
}

/// The optimisation state, in Ceres' raw-array layout. Quaternions are Eigen order
/// [x, y, z, w] (the EigenQuaternionManifold's), not the file order.
struct State {
  std::vector<double> q;  // 4 per knot
  std::vector<double> v;  // 3 per knot
  std::vector<double> b;  // 3 per bias segment
  double field[2] = {0.0, 0.0};
  double hard_iron[3] = {0.0, 0.0, 0.0};
  double soft_iron[5] = {0.0, 0.0, 0.0, 0.0, 0.0};  ///< SoftIronCorrection
  double acc_bias[3] = {0.0, 0.0, 0.0};
  double gyr_scale[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};  ///< S, row-major: ω_corr = ω + S ω − b
  /// Hard iron of each compensated disturbance segment (3 per segment), and the segment of
  /// each knot interval (−1: none, the global hard_iron applies).
  std::vector<double> seg_hi;
  std::vector<int> knot_seg;

  double* qk(int i) { return &q[4 * i]; }
  double* vk(int i) { return &v[3 * i]; }
  double* bs(int s) { return &b[3 * s]; }
  Quat Q(int i) const { return Quat(q[4 * i + 3], q[4 * i], q[4 * i + 1], q[4 * i + 2]); }
  void SetQ(int i, const Quat& x) {
    const Quat u = x.normalized();
    q[4 * i] = u.x();
    q[4 * i + 1] = u.y();
    q[4 * i + 2] = u.z();
    q[4 * i + 3] = u.w();
  }
  Vec3 B(int s) const { return Vec3(b[3 * s], b[3 * s + 1], b[3 * s + 2]); }
  Mat3 GyrScale() const {
    return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(gyr_scale);
  }
  Vec3 AccBias() const { return Vec3(acc_bias[0], acc_bias[1], acc_bias[2]); }
  Vec3 HardIron() const { return Vec3(hard_iron[0], hard_iron[1], hard_iron[2]); }
  /// The hard iron that applies at knot interval i.
  double* HardIronAt(int i) { return knot_seg[i] < 0 ? hard_iron : &seg_hi[3 * knot_seg[i]]; }
  Vec3 HardIronAtV(int i) const {
    if (knot_seg[i] < 0) return HardIron();
    const double* h = &seg_hi[3 * knot_seg[i]];
    return Vec3(h[0], h[1], h[2]);
  }
  /// A = I + S of the joint soft iron (identity unless estimated).
  Mat3 SoftIron() const;
  /// The corrected knot-frame mean field of interval i: mean ΔR_k A (m_k − b) with the global
  /// hard iron and soft iron, or m̄ − D̄ b_seg inside a compensated segment (no soft iron).
  Vec3 KnotMag(const KnotInterval& k, int i) const;
};

/// Per-knot magnetometer quantities of the current solution, for disturbance detection.
struct KnotField {
  std::vector<double> norm;     // |m_S|
  std::vector<double> dip;      // rad, positive down
  std::vector<double> heading;  // rad: angle of the horizontal earth-frame field from north
};

KnotField ComputeKnotField(const std::vector<KnotInterval>& iv, const State& st);

/// Model-based compensation of disturbed stretches (Fan et al. 2018, Sec. 2.2.2): a magnet
/// or ferrous part attached to the sensor adds a constant sensor-frame field, i.e. a hard iron
/// that holds only while it is attached. For each run of disturbed knots lasting at least
/// p.min_s, fit that offset by least squares against the reference field seen
/// through the current orientation,
///   min_b Σ_i | m̄_i − D̄_i b − R_i^T h_E |²   →   (Σ D̄_iᵀD̄_i) b = Σ D̄_iᵀ (m̄_i − R_i^T h_E),
/// trimmed: refitted on the knots whose residual stays below a tolerance that tightens from 4x
/// to 1x p.fit_rel·|h_E|, since a detected run usually extends past the attachment.
/// When the kept knots are at least half the run and the offset removes three quarters of
/// their squared residual, they are compensated and used again; a disturbance that is not
/// attached to the sensor (a stationary magnet, a moving phone) fails the fit and stays
/// rejected.
void CompensateSegments(const std::vector<KnotInterval>& iv, const std::vector<double>& knot_t,
                        const Vec3& h_E, const SegmentHardIronParams& p, bool verbose,
                        std::vector<bool>* bad, State* st);

/// The per-sample trajectory: between knots i and i+1 the gyro is integrated forward from knot
/// i and backward from knot i+1 (bias of segment knot_bias_seg[i], scale S) and the two are
/// blended linearly. Extra columns: mag_disturbed, mag_compensated, acc_disturbed (low-passed
/// |R a + g_E| over ±0.05 s above acc_threshold, m/s²) and rest. Writes the flagged
/// fraction of acc_disturbed to *acc_disturbed_fraction.
Trajectory SampleTrajectory(const ImuLog& log, const std::vector<int>& knots,
                            const std::vector<int>& knot_bias_seg, const State& st, bool use_mag,
                            const std::vector<bool>& mag_bad, const std::vector<bool>& rest,
                            double acc_threshold, double* acc_disturbed_fraction);

}  // namespace mimu::smoother::internal

#endif  // MIMU_SMOOTHER_STATE_H_
