#include "calib/hard_iron_segments.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "calib/mag_sphere.h"
#include "core/conventions.h"
#include "core/error.h"
#include "core/format.h"
#include "core/imu_checks.h"
#include "core/signal.h"

namespace mimu::calib {
namespace {

/// Fewest gyro-aided differences of one estimate (3 unknowns, and a trimming pass).
constexpr int kMinDifferences = 10;
/// Differences whose residual exceeds this many times the rms are left out in a second pass
/// (spikes, a moment of disturbance); 3: beyond Gaussian noise.
constexpr double kTrimSigmas = 3.0;
/// Median of the χ² distribution with 3 degrees of freedom (the scale of the consecutive
/// differences' statistics under the windows' own standard errors).
constexpr double kChi2Median3 = 2.365974;

/// Cumulative orientation R_k (IMU frame at sample k to the frame of sample 0) from the gyro,
/// in the toolkit's sequence convention (core/conventions.h IntegrateGyroStep).
std::vector<Mat3> IntegrateRotations(const VecX& t, const MatX3& gyr) {
  std::vector<Mat3> R(static_cast<size_t>(t.size()));
  Quat q = Quat::Identity();
  for (int k = 0; k < t.size(); ++k) {
    if (k > 0) {
      const Vec3 w = gyr.row(k).transpose();
      if (w.allFinite()) q = IntegrateGyroStep(q, w, t[k] - t[k - 1]);
    }
    R[static_cast<size_t>(k)] = QuatToMatrix(q);
  }
  return R;
}

/// The least squares of u_{k+L} − ΔR_kᵀ u_k = (I − ΔR_kᵀ) c over k in [first, last − lag], with
/// one trimming pass (kTrimSigmas).
GyroAidedHardIron SolveGyroAided(const std::vector<Mat3>& R, const MatX3& u, int first, int last,
                                 int lag) {
  GyroAidedHardIron out;
  struct Diff {
    Mat3 G;
    Vec3 y;
  };
  std::vector<Diff> d;
  for (int k = first; k + lag <= last; ++k) {
    const Vec3 a = u.row(k).transpose(), b = u.row(k + lag).transpose();
    if (!a.allFinite() || !b.allFinite()) continue;
    const Mat3 dRt =
        (R[static_cast<size_t>(k)].transpose() * R[static_cast<size_t>(k + lag)]).transpose();
    d.push_back({Mat3::Identity() - dRt, b - dRt * a});
  }
  double limit = std::numeric_limits<double>::infinity();
  for (int pass = 0; pass < 2; ++pass) {
    Mat3 H = Mat3::Zero();
    Vec3 g = Vec3::Zero();
    int n = 0;
    for (const Diff& e : d) {
      if (pass > 0 && (e.y - e.G * out.c).norm() > limit) continue;
      H += e.G.transpose() * e.G;
      g += e.G.transpose() * e.y;
      ++n;
    }
    if (n < kMinDifferences) return GyroAidedHardIron{};
    const Eigen::SelfAdjointEigenSolver<Mat3> es(H);
    const Vec3 ev = es.eigenvalues();  // ascending
    if (!(ev[2] > 0.0) || !(ev[0] > 1e-12 * ev[2])) return GyroAidedHardIron{};
    out.c = es.eigenvectors() * ev.cwiseInverse().asDiagonal() * es.eigenvectors().transpose() * g;
    double ss = 0.0;
    for (const Diff& e : d) {
      const double r = (e.y - e.G * out.c).norm();
      if (pass > 0 && r > limit) continue;
      ss += r * r;
    }
    // Each difference holds two readings' noise: var(y) = 2σ² per component, taken as is (the
    // noise scale of FitHardIronSegments absorbs the neighbouring differences' correlation).
    const double var = ss / std::max(1, 3 * n - 3);
    out.rms_residual = std::sqrt(var);
    out.information = H / std::max(var, 1e-300);
    out.conditioning = ev[0] / ev[2];
    out.differences = n;
    limit = kTrimSigmas * std::sqrt(3.0 * var);
  }
  out.ok = true;
  return out;
}

/// A window's (or a pooled run's) estimate in information form.
struct WindowEstimate {
  int first = 0, last = 0;  ///< sample range, inclusive
  Mat3 info = Mat3::Zero();
  Vec3 info_c = Vec3::Zero();  ///< info · c
  Vec3 c = Vec3::Zero();
  double conditioning = 0.0;
};

/// Pooled estimate of windows [i, j): Σ I and its mean; false when Σ I is singular.
bool Pool(const std::vector<WindowEstimate>& w, int i, int j, Mat3* info, Vec3* c) {
  Mat3 I = Mat3::Zero();
  Vec3 Ic = Vec3::Zero();
  for (int k = i; k < j; ++k) {
    I += w[static_cast<size_t>(k)].info;
    Ic += w[static_cast<size_t>(k)].info_c;
  }
  const Eigen::SelfAdjointEigenSolver<Mat3> es(I);
  const Vec3 ev = es.eigenvalues();
  if (!(ev[2] > 0.0) || !(ev[0] > 1e-12 * ev[2])) return false;
  *info = I;
  *c = es.eigenvectors() * ev.cwiseInverse().asDiagonal() * es.eigenvectors().transpose() * Ic;
  return true;
}

/// χ² of the difference of two estimates given their information matrices.
double DifferenceChi2(const Mat3& Ia, const Vec3& ca, const Mat3& Ib, const Vec3& cb) {
  const Mat3 cov = Ia.inverse() + Ib.inverse();
  const Vec3 d = ca - cb;
  return d.dot(cov.ldlt().solve(d));
}

/// Binary segmentation of windows [i, j): the split with the largest χ² among those whose step
/// is at least min_step, kept when above threshold; recursion on both sides.
void BinarySegmentation(const std::vector<WindowEstimate>& w, int i, int j, double threshold,
                        double min_step, std::vector<int>* splits) {
  if (j - i < 2) return;
  double best = -1.0;
  int best_k = -1;
  for (int k = i + 1; k < j; ++k) {
    Mat3 Il, Ir;
    Vec3 cl, cr;
    if (!Pool(w, i, k, &Il, &cl) || !Pool(w, k, j, &Ir, &cr)) continue;
    if ((cl - cr).norm() < min_step) continue;
    const double chi2 = DifferenceChi2(Il, cl, Ir, cr);
    if (chi2 > best) {
      best = chi2;
      best_k = k;
    }
  }
  if (best_k < 0 || !(best > threshold)) return;
  BinarySegmentation(w, i, best_k, threshold, min_step, splits);
  splits->push_back(best_k);
  BinarySegmentation(w, best_k, j, threshold, min_step, splits);
}

/// Relative norm residual of a calibrated-frame reading u with offset c and field F.
double NormResidual(const MatX3& u, int i, const Vec3& c, double F) {
  return ((u.row(i).transpose() - c).norm() - F) / F;
}

/// std/mean of the norms.
double RelativeSpread(const std::vector<double>& x) {
  if (x.size() < 2) return 0.0;
  double s = 0.0, s2 = 0.0;
  for (double v : x) s += v;
  const double mean = s / static_cast<double>(x.size());
  for (double v : x) s2 += (v - mean) * (v - mean);
  return std::sqrt(s2 / static_cast<double>(x.size() - 1)) / mean;
}

int TypeRank(MagFitType t) {
  switch (t) {
    case MagFitType::kFull:
      return 4;
    case MagFitType::kSymmetric:
      return 3;
    case MagFitType::kDiagonal:
      return 2;
    default:
      return 1;
  }
}

/// A stretch of samples with one hard iron, before fitting.
struct Stretch {
  int first = 0, last = 0;
  Vec3 c = Vec3::Zero();                  ///< pooled gyro-aided offset
  double F = 0.0;                         ///< median |u − c|
  int first_window = 0, last_window = 0;  ///< its windows, inclusive
};

}  // namespace

io::Choices<HardIronSegmentsMode> HardIronSegmentsModeChoices() {
  return {{"off", HardIronSegmentsMode::kOff}, {"auto", HardIronSegmentsMode::kAuto}};
}

const char* HardIronSegmentsModeName(HardIronSegmentsMode mode) {
  for (const auto& c : HardIronSegmentsModeChoices()) {
    if (c.second == mode) return c.first;
  }
  return "?";
}

double ChiSquare3Survival(double x) {
  if (!(x > 0.0)) return 1.0;
  return std::erfc(std::sqrt(x / 2.0)) + std::sqrt(2.0 * x / kPi) * std::exp(-x / 2.0);
}

double ChiSquare3Quantile(double survival) {
  double lo = 0.0, hi = 1.0;
  while (ChiSquare3Survival(hi) > survival && hi < 1e6) hi *= 2.0;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    (ChiSquare3Survival(mid) > survival ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

GyroAidedHardIron EstimateGyroAidedHardIron(const VecX& t, const MatX3& gyr, const MatX3& u,
                                            int first, int last, int lag) {
  if (first < 0 || last >= t.size() || lag < 1 || gyr.rows() != t.size() || u.rows() != t.size()) {
    throw Error("gyro-aided hard iron: sample range or sizes out of bounds");
  }
  VecX ts = t.segment(first, last - first + 1);
  const std::vector<Mat3> R = IntegrateRotations(ts, gyr.middleRows(first, last - first + 1));
  std::vector<Mat3> Rfull(static_cast<size_t>(t.size()), Mat3::Identity());
  for (int k = first; k <= last; ++k)
    Rfull[static_cast<size_t>(k)] = R[static_cast<size_t>(k - first)];
  return SolveGyroAided(Rfull, u, first, last, lag);
}

namespace {

/// The detection frame from the gyro: T = R_imu_mag · A (up to scale) of
/// T m_{k+L} − ΔR_kᵀ T m_k = (I − ΔR_kᵀ) c_w with an offset c_w per window, so that a hard-iron
/// step does not bend it (a norm fit over a log with a step compromises its soft iron and
/// rotation between the two hard irons, and in a wrong frame the gyro-aided model does not
/// hold). The offsets are eliminated per window (Schur complement of their 3 x 3 blocks) and
/// T is the eigenvector of the smallest eigenvalue of the reduced 9 x 9 normal matrix, scaled
/// to trace(A) = 3 with A = (TᵀT)^½ (the toolkit's gain convention). false when the two smallest
/// eigenvalues are not well apart (too little rotation to tell T) or T is not a proper,
/// well-conditioned map (condition above max_condition).
bool GyroAidedFrame(const std::vector<Mat3>& R, const MatX3& mag, int win, int lag,
                    double max_condition, Mat3* T_out) {
  using Mat9 = Eigen::Matrix<double, 9, 9>;
  using Mat93 = Eigen::Matrix<double, 9, 3>;
  const int n = static_cast<int>(mag.rows());
  std::vector<Mat9> S_w;  // per window, the reduced normal matrix
  for (int first = 0; first + win <= n; first += win) {
    const int last = first + win - 1;
    Mat9 Hxx = Mat9::Zero();
    Mat93 Hxc = Mat93::Zero();
    Mat3 Hcc = Mat3::Zero();
    for (int k = first; k + lag <= last; ++k) {
      const Vec3 ma = mag.row(k).transpose(), mb = mag.row(k + lag).transpose();
      if (!ma.allFinite() || !mb.allFinite()) continue;
      const Mat3 dRt =
          (R[static_cast<size_t>(k)].transpose() * R[static_cast<size_t>(k + lag)]).transpose();
      // e = B vec(T) − G c with B = [mb_j I − ma_j ΔRᵀ]_j (vec column-major), G = I − ΔRᵀ.
      Eigen::Matrix<double, 3, 9> B;
      for (int j = 0; j < 3; ++j) B.block<3, 3>(0, 3 * j) = mb[j] * Mat3::Identity() - ma[j] * dRt;
      const Mat3 G = Mat3::Identity() - dRt;
      Hxx += B.transpose() * B;
      Hxc -= B.transpose() * G;
      Hcc += G.transpose() * G;
    }
    const Eigen::SelfAdjointEigenSolver<Mat3> es(Hcc);
    const Vec3 ev = es.eigenvalues();
    // Windows turning about two axes only (kMinOrientedConditioning, mag_sphere.h): in the
    // others c_w is free along the axis and eliminating it leaves mostly noise.
    if (!(ev[2] > 0.0) || !(ev[0] > kMinOrientedConditioning * ev[2])) continue;
    const Mat3 Hcc_inv =
        es.eigenvectors() * ev.cwiseInverse().asDiagonal() * es.eigenvectors().transpose();
    S_w.push_back(Hxx - Hxc * Hcc_inv * Hxc.transpose());
  }
  if (S_w.size() < 2) return false;
  // A window a step falls in fits no single c_w: its residual cost stands out. Solve, leave out
  // the windows costing more than kOutlierCost times the median, solve again (twice).
  constexpr double kOutlierCost = 4.0;
  std::vector<bool> keep(S_w.size(), true);
  Eigen::SelfAdjointEigenSolver<Mat9> es;
  for (int pass = 0; pass < 3; ++pass) {
    Mat9 S = Mat9::Zero();
    for (size_t k = 0; k < S_w.size(); ++k)
      if (keep[k]) S += S_w[k];
    es.compute(S);
    if (pass == 2) break;
    const Eigen::Matrix<double, 9, 1> x0 = es.eigenvectors().col(0);
    std::vector<double> cost;
    for (const Mat9& Sk : S_w) cost.push_back(x0.dot(Sk * x0));
    const double med = Median(cost);
    for (size_t k = 0; k < S_w.size(); ++k) keep[k] = cost[k] <= kOutlierCost * med;
  }
  const Eigen::Matrix<double, 9, 1> ev = es.eigenvalues();
  // A determined T stands out: the next eigenvalue at least 10 times the smallest (about 3
  // times in residual rms); otherwise some direction of T is hardly seen by the data. (Measured
  // 34–60 on the simulated routine and on BROAD 33 and 35, docs/tuning.md.)
  constexpr double kMinEigenGap = 10.0;
  if (!(ev[1] > kMinEigenGap * std::max(ev[0], 1e-300))) return false;
  const Eigen::Matrix<double, 9, 1> x = es.eigenvectors().col(0);
  Mat3 T;
  for (int j = 0; j < 3; ++j) T.col(j) = x.segment<3>(3 * j);
  if (T.determinant() < 0.0) T = -T;
  const Eigen::JacobiSVD<Mat3> svd(T, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vec3 sv = svd.singularValues();
  if (!(sv[2] > 0.0) || !(sv[0] / sv[2] <= max_condition)) return false;
  // A = V Σ Vᵀ, trace Σ: scale to trace(A) = 3.
  *T_out = T * (3.0 / sv.sum());
  return true;
}

/// FitHardIronSegments with the detection in the frame u = M · m.
HardIronSegmentation SegmentInFrame(const ImuLog& raw, const Vec3& gyr_bias, const Mat3& gyr_scale,
                                    const MagFit* single, MagFitType type,
                                    const MagFitParams& mag_params, const HardIronSegmentParams& p,
                                    const Mat3& M, bool frame_from_gyro) {
  HardIronSegmentation out;
  const int n = raw.size();
  const Mat3 M_inv = M.inverse();
  const MatX3 u = raw.mag * M.transpose();
  const MatX3 gyr = (raw.gyr.rowwise() - gyr_bias.transpose()) * gyr_scale.transpose();
  const std::vector<Mat3> R = IntegrateRotations(raw.t, gyr);
  const double rate = 1.0 / raw.MeanDt();
  const int lag = std::max(1, static_cast<int>(std::lround(p.lag_s * rate)));
  const int win = std::max(4 * lag, static_cast<int>(std::lround(p.window_s * rate)));
  const int n_win = std::max(1, n / win);
  // The field's scale for the step and determination limits: the single fit's F, else the
  // median reading norm (a hard iron of a few % of F moves it little).
  double F0 = single ? single->field_magnitude : 0.0;
  if (!(F0 > 0.0)) {
    std::vector<double> norms;
    for (int i = 0; i < n; ++i)
      if (u.row(i).allFinite()) norms.push_back(u.row(i).norm());
    F0 = norms.empty() ? 0.0 : Median(norms);
  }
  if (!(F0 > 0.0)) {
    out.why = "no finite magnetometer readings";
    return out;
  }
  const double min_step = p.min_step_rel * F0;

  // Per-window gyro-aided estimates. A window is a run of chunks of window_s (the last chunk
  // takes the remainder), grown until its standard errors are below the smallest step of
  // interest (a hand calibration's single-axis moves between held poses need several chunks),
  // but not beyond min_segment_s, so that it does not straddle two changes; a run that does not
  // get there (rest, one axis) takes no part: it says nothing about a step, and the norm places
  // the boundaries.
  const int max_chunks =
      std::max(1, static_cast<int>(std::ceil(p.min_segment_s / p.window_s - 1e-9)));
  std::vector<WindowEstimate> w;
  for (int k = 0; k < n_win;) {
    const int first = k * win;
    bool found = false;
    int used = 1;
    for (; used <= max_chunks && k + used <= n_win; ++used) {
      const int last = k + used == n_win ? n - 1 : (k + used) * win - 1;
      const GyroAidedHardIron g = SolveGyroAided(R, u, first, last, lag);
      if (!g.ok) continue;
      const Vec3 std_c = g.information.inverse().diagonal().cwiseSqrt();
      if (!(std_c.maxCoeff() <= min_step)) continue;
      WindowEstimate e;
      e.first = first;
      e.last = last;
      e.info = g.information;
      e.c = g.c;
      e.info_c = g.information * g.c;
      e.conditioning = g.conditioning;
      w.push_back(e);
      found = true;
      break;
    }
    // Undetermined: move on by one chunk (the next window may start where the motion does).
    k += found ? used : 1;
  }
  out.windows = static_cast<int>(w.size());
  if (w.size() < 2) {
    out.why = "fewer than two windows determine the hard iron by the gyro (too little rotation)";
    return out;
  }
  // Noise scale: the consecutive windows' differences against the scatter their standard
  // errors predict (median of χ²₃); a step between segments affects only a few of them.
  std::vector<double> chi2;
  for (size_t k = 0; k + 1 < w.size(); ++k) {
    if (w[k + 1].first != w[k].last + 1) continue;
    chi2.push_back(DifferenceChi2(w[k].info, w[k].c, w[k + 1].info, w[k + 1].c));
  }
  if (chi2.empty()) {
    out.why = "no two consecutive windows determine the hard iron (no noise scale)";
    return out;
  }
  const double s2 = std::max(1.0, Median(chi2) / kChi2Median3);
  out.noise_scale = std::sqrt(s2);
  for (WindowEstimate& e : w) {
    e.info /= s2;
    e.info_c /= s2;
  }
  out.threshold = ChiSquare3Quantile(p.false_alarm_probability / static_cast<double>(w.size()));
  Mat3 I_all;
  Vec3 c_all;
  if (!Pool(w, 0, static_cast<int>(w.size()), &I_all, &c_all)) {
    out.why = "the pooled gyro-aided estimate is singular";
    return out;
  }
  std::vector<int> splits;
  BinarySegmentation(w, 0, static_cast<int>(w.size()), out.threshold, min_step, &splits);
  if (splits.empty()) {
    out.why = "no change point of the hard iron (no step of " +
              FormatFixed(100.0 * p.min_step_rel, 1) +
              " % of the field beyond its standard errors)";
    return out;
  }

  // A window the change falls in belongs to neither side: from the stretch's ends, windows
  // whose estimate differs from the stretch's by more than the split threshold (χ²₃ of their
  // own standard errors) are left to the boundary search, which takes them in.
  auto TrimEdges = [&](Stretch* sp) {
    Stretch& s = *sp;
    Mat3 I;
    for (;;) {
      if (s.last_window <= s.first_window) break;
      const WindowEstimate& a = w[static_cast<size_t>(s.first_window)];
      const WindowEstimate& b = w[static_cast<size_t>(s.last_window)];
      const double ca = (a.c - s.c).dot(a.info * (a.c - s.c));
      const double cb = (b.c - s.c).dot(b.info * (b.c - s.c));
      if (std::max(ca, cb) <= out.threshold) break;
      (ca >= cb ? s.first_window : s.last_window) += ca >= cb ? 1 : -1;
      Vec3 c;
      if (!Pool(w, s.first_window, s.last_window + 1, &I, &c)) break;
      s.c = c;
    }
    s.first = w[static_cast<size_t>(s.first_window)].first;
    s.last = w[static_cast<size_t>(s.last_window)].last;
  };
  // Stretches of windows, pooled: the core from the first to the last window of each.
  std::vector<Stretch> st;
  {
    std::vector<int> edges = {0};
    for (int e : splits) edges.push_back(e);
    edges.push_back(static_cast<int>(w.size()));
    for (size_t k = 0; k + 1 < edges.size(); ++k) {
      Stretch s;
      s.first_window = edges[k];
      s.last_window = edges[k + 1] - 1;
      s.first = w[static_cast<size_t>(s.first_window)].first;
      s.last = w[static_cast<size_t>(s.last_window)].last;
      Mat3 I;
      if (!Pool(w, edges[k], edges[k + 1], &I, &s.c)) {
        out.why = "a stretch's pooled gyro-aided estimate is singular";
        return out;
      }
      TrimEdges(&s);
      std::vector<double> norms;
      for (int i = s.first; i <= s.last; ++i)
        if (u.row(i).allFinite()) norms.push_back((u.row(i).transpose() - s.c).norm());
      s.F = Median(norms);
      st.push_back(s);
    }
  }
  // A split the norm does not support is undone: of two neighbouring stretches whose own
  // offsets leave a norm spread over their cores above max_spread_ratio times that of their
  // pooled offset (a drift of the gyro-aided estimates, not a step), the least supported pair is
  // merged first, until every split is supported.
  auto add_norms = [&](const Stretch& s, const Vec3& c, std::vector<double>* out_norms) {
    for (int i = s.first; i <= s.last; ++i)
      if (u.row(i).allFinite()) out_norms->push_back((u.row(i).transpose() - c).norm());
  };
  while (st.size() >= 2) {
    double worst = -1.0;
    size_t worst_k = 0;
    Vec3 worst_c = Vec3::Zero();
    for (size_t k = 0; k + 1 < st.size(); ++k) {
      Mat3 I;
      Vec3 c_m;
      if (!Pool(w, st[k].first_window, st[k + 1].last_window + 1, &I, &c_m)) continue;
      std::vector<double> own, merged;
      add_norms(st[k], st[k].c, &own);
      add_norms(st[k + 1], st[k + 1].c, &own);
      add_norms(st[k], c_m, &merged);
      add_norms(st[k + 1], c_m, &merged);
      const double ratio = RelativeSpread(own) / RelativeSpread(merged);
      if (ratio > worst) {
        worst = ratio;
        worst_k = k;
        worst_c = c_m;
      }
    }
    if (!(worst > p.max_spread_ratio)) break;
    Stretch& a = st[worst_k];
    const Stretch& b = st[worst_k + 1];
    a.last_window = b.last_window;
    a.last = b.last;
    a.c = worst_c;
    TrimEdges(&a);
    std::vector<double> norms;
    add_norms(a, a.c, &norms);
    a.F = Median(norms);
    st.erase(st.begin() + static_cast<std::ptrdiff_t>(worst_k) + 1);
  }
  if (st.size() < 2) {
    out.why = "change points found, but no step lowers the norm spread below " +
              FormatFixed(100.0 * p.max_spread_ratio, 0) + " % of one hard iron's";
    return out;
  }
  // A sample is explained by a stretch when its relative norm residual is within the norm
  // fit's robust scale or three robust standard deviations (1.4826 MAD) of the stretch's own
  // residuals, whichever is larger (a lab field's inhomogeneity spreads |m| by 1–2 %: BROAD's
  // undisturbed trials); runs of unexplained samples are joined across gaps shorter than the lag.
  constexpr double kMadToSigma = 1.4826;
  constexpr double kExplainedSigmas = 3.0;
  double tau = mag_params.norm_loss_scale;
  for (const Stretch& x : st) {
    std::vector<double> r;
    for (int i = x.first; i <= x.last; ++i) {
      const double v = NormResidual(u, i, x.c, x.F);
      if (std::isfinite(v)) r.push_back(std::abs(v));
    }
    if (!r.empty()) tau = std::max(tau, kExplainedSigmas * kMadToSigma * Median(r));
  }
  auto explained = [&](const Stretch& s, int i) {
    const double r = NormResidual(u, i, s.c, s.F);
    return !std::isfinite(r) || std::abs(r) <= tau;
  };
  std::vector<std::pair<int, int>> transient_idx;
  // Each boundary to the sample: the split minimising the clipped squared norm residuals of the
  // two offsets, within the last window of one stretch and the first of the next (and any
  // undetermined windows between); the transient: the samples around it neither explains.
  for (size_t k = 0; k + 1 < st.size(); ++k) {
    Stretch& a = st[k];
    Stretch& b = st[k + 1];
    const int lo = w[static_cast<size_t>(a.last_window)].first;
    const int hi = w[static_cast<size_t>(b.first_window)].last;
    auto rho = [&](const Stretch& s, int i) {
      const double r = NormResidual(u, i, s.c, s.F);
      return std::isfinite(r) ? std::min(r * r, tau * tau) : 0.0;
    };
    double right = 0.0;
    for (int i = lo; i <= hi; ++i) right += rho(b, i);
    double left = 0.0, best = right;
    int best_p = lo;
    for (int q = lo; q <= hi; ++q) {
      left += rho(a, q);
      right -= rho(b, q);
      if (left + right < best) {
        best = left + right;
        best_p = q + 1;
      }
    }
    auto unexplained = [&](int i) { return !explained(a, i) && !explained(b, i); };
    int t0 = best_p, t1 = best_p - 1;  // empty
    for (int i = best_p - 1, quiet = 0; i >= lo && quiet < lag; --i) {
      if (unexplained(i)) {
        t0 = i;
        quiet = 0;
      } else {
        ++quiet;
      }
    }
    for (int i = best_p, quiet = 0; i <= hi && quiet < lag; ++i) {
      if (unexplained(i)) {
        t1 = i;
        quiet = 0;
      } else {
        ++quiet;
      }
    }
    a.last = t0 - 1;
    b.first = t1 + 1;
    out.change_times_s.push_back(raw.t[std::min(best_p, n - 1)]);
    if (t1 >= t0) transient_idx.push_back({t0, t1});
  }
  // Before the first and after the last stretch's windows: the samples its offset explains,
  // outward from its core until a run of the lag's length is unexplained; the rest a transient.
  {
    // The outer window may hold the end of a rest with another hard iron and the handling: the
    // stretch starts at its first run of the lag's length that its offset explains (and ends at
    // its last), then extends outward.
    Stretch& f = st.front();
    for (int i = f.first, run = 0; i <= f.last; ++i) {
      run = explained(f, i) ? run + 1 : 0;
      if (run >= lag) {
        f.first = i - run + 1;
        break;
      }
    }
    Stretch& l0 = st.back();
    for (int i = l0.last, run = 0; i >= l0.first; --i) {
      run = explained(l0, i) ? run + 1 : 0;
      if (run >= lag) {
        l0.last = i + run - 1;
        break;
      }
    }
    int start = f.first;
    for (int i = f.first - 1, quiet = 0; i >= 0 && quiet < lag; --i) {
      if (explained(f, i)) {
        start = i;
        quiet = 0;
      } else {
        ++quiet;
      }
    }
    if (start <= lag) start = 0;  // a rest shorter than the lag is no transient
    f.first = start;
    if (start > 0) transient_idx.push_back({0, start - 1});
    Stretch& l = st.back();
    int end = l.last;
    for (int i = l.last + 1, quiet = 0; i < n && quiet < lag; ++i) {
      if (explained(l, i)) {
        end = i;
        quiet = 0;
      } else {
        ++quiet;
      }
    }
    if (end >= n - 1 - lag) end = n - 1;
    l.last = end;
    if (end < n - 1) transient_idx.push_back({end + 1, n - 1});
  }
  // Too-short stretches go to the transient.
  std::vector<Stretch> kept;
  for (const Stretch& s : st) {
    if (s.last >= s.first && raw.t[s.last] - raw.t[s.first] >= p.min_segment_s) {
      kept.push_back(s);
    } else if (s.last >= s.first) {
      transient_idx.push_back({s.first, s.last});
    }
  }
  std::sort(transient_idx.begin(), transient_idx.end());
  for (const auto& tr : transient_idx)
    out.transients.push_back({raw.t[tr.first], raw.t[tr.second]});
  if (kept.size() < 2) {
    out.why = "change points found, but fewer than two segments last " +
              FormatFixed(p.min_segment_s, 1) + " s";
    return out;
  }
  // The evidence, before any fit: the norm spread over the segments' samples with each
  // stretch's own gyro-aided offset against one hard iron (the single fit's, else the pooled
  // gyro-aided offset of the whole log).
  {
    std::vector<double> one, own;
    for (const Stretch& s : kept) {
      for (int i = s.first; i <= s.last; ++i) {
        if (!u.row(i).allFinite()) continue;
        own.push_back((u.row(i).transpose() - s.c).norm());
        one.push_back(
            single ? (single->soft_iron * (raw.mag.row(i).transpose() - single->hard_iron)).norm()
                   : (u.row(i).transpose() - c_all).norm());
      }
    }
    out.norm_spread_single = RelativeSpread(one);
    out.norm_spread_segmented = RelativeSpread(own);
    if (!(out.norm_spread_segmented <= p.max_spread_ratio * out.norm_spread_single)) {
      out.why = "change points found, but the segments' norm spread " +
                FormatFixed(100.0 * out.norm_spread_segmented, 2) + " % is not below " +
                FormatFixed(100.0 * p.max_spread_ratio, 0) + " % of one hard iron's " +
                FormatFixed(100.0 * out.norm_spread_single, 2) + " %";
      return out;
    }
  }

  // Per-segment fits of the type asked for; the best-determined one's soft iron and rotation
  // are shared.
  std::vector<ImuLog> logs;
  for (const Stretch& s : kept) logs.push_back(SliceImuLog(raw, s.first, s.last + 1));
  for (size_t k = 0; k < kept.size(); ++k) {
    try {
      MagFit f = FitMagnetometer(logs[k], type, mag_params);
      const bool better =
          out.shared_segment < 0 || TypeRank(f.type) > TypeRank(out.shared.type) ||
          (TypeRank(f.type) == TypeRank(out.shared.type) && f.samples > out.shared.samples);
      if (better) {
        out.shared = f;
        out.shared_segment = static_cast<int>(k);
      }
    } catch (const Error&) {
      // Not determined alone: the segment takes the shared soft iron below.
    }
  }
  const bool shared_from_segment = out.shared_segment >= 0;
  if (!shared_from_segment) {
    // No segment determines a soft iron: the single fit's when there is one, else the identity.
    if (single) {
      out.shared = *single;
    } else {
      out.shared = MagFit{};
      std::vector<double> norms;
      for (const Stretch& s : kept) norms.push_back(s.F);
      out.shared.field_magnitude = Median(norms);
    }
  }
  // Each segment's hard iron with a shared soft iron and rotation (`sh`); throws the refusal of
  // a segment nothing determines.
  auto fit_all = [&](MagFit* sh, std::vector<HardIronSegmentFit>* segs,
                     std::vector<double>* seg_norms) {
    const Mat3 A = sh->soft_iron;
    const Mat3 Ms = QuatToMatrix(sh->q_imu_mag) * A;
    const Mat3 Ms_inv = Ms.inverse();
    const Mat3 A_inv = A.inverse();
    // The identity norm fits first: the field magnitude is the earth's, the same in every
    // segment, so the shared F is their median (by readings' weight, each fit once).
    std::vector<std::optional<MagFit>> id_fits(kept.size());
    std::vector<std::string> id_refusals(kept.size());
    std::vector<double> fs;
    for (size_t k = 0; k < kept.size(); ++k) {
      ImuLog corrected = logs[k];
      corrected.mag = logs[k].mag * A.transpose();
      try {
        id_fits[k] = FitMagnetometer(corrected, MagFitType::kIdentity, mag_params);
        fs.push_back(id_fits[k]->field_magnitude);
      } catch (const Error& e) {
        id_refusals[k] = e.what();
      }
    }
    const double F_s =
        !fs.empty() ? Median(fs) : (sh->field_magnitude > 0.0 ? sh->field_magnitude : F0);
    sh->field_magnitude = F_s;
    for (size_t k = 0; k < kept.size(); ++k) {
      const Stretch& s = kept[k];
      HardIronSegmentFit sf;
      sf.first = s.first;
      sf.last = s.last;
      sf.t_start_s = raw.t[s.first];
      sf.t_end_s = raw.t[s.last];
      // The hard iron with the shared soft iron: the identity norm fit on A·m gives A·b.
      try {
        if (!id_fits[k]) throw Error(id_refusals[k]);
        const MagFit& f = *id_fits[k];
        sf.hard_iron = A_inv * f.hard_iron;
        const Mat3 cov_c = f.hard_iron_std.cwiseAbs2().asDiagonal();
        sf.hard_iron_std = (A_inv * cov_c * A_inv.transpose()).diagonal().cwiseSqrt();
        sf.coverage = f.coverage;
        sf.method = "norm fit";
      } catch (const Error& e) {
        sf.norm_fit_refusal = e.what();
        // The gyro-aided estimate in the shared frame (c = R A b) over the segment.
        const MatX3 us = logs[k].mag * Ms.transpose();
        const MatX3 gs = (logs[k].gyr.rowwise() - gyr_bias.transpose()) * gyr_scale.transpose();
        const GyroAidedHardIron g =
            EstimateGyroAidedHardIron(logs[k].t, gs, us, 0, logs[k].size() - 1, lag);
        Vec3 std_b = Vec3::Constant(std::numeric_limits<double>::infinity());
        if (g.ok) {
          const Mat3 cov_b = Ms_inv * (s2 * g.information.inverse()) * Ms_inv.transpose();
          std_b = cov_b.diagonal().cwiseSqrt();
        }
        // With the field magnitude shared (the earth field is the same with a magnet attached)
        // the norm determines the hard iron from a cap of directions too: the known-radius
        // sphere fit from the gyro-aided start, where its standard errors allow.
        std::vector<Vec3> pts;
        pts.reserve(static_cast<size_t>(us.rows()));
        for (int i = 0; i < us.rows(); ++i) pts.push_back(us.row(i).transpose());
        SphereFitParams sp;
        Vec3 c_std = Vec3::Constant(std::numeric_limits<double>::infinity());
        // Start: the gyro-aided estimate, else the stretch's pooled one of the detection.
        const Vec3 start = g.ok ? g.c : Vec3(Ms * (M_inv * s.c));
        const SphereFit known = FitSphereKnownRadius(pts, F_s, start, sp, &c_std);
        const Vec3 known_std =
            (Ms_inv * c_std.cwiseAbs2().asDiagonal() * Ms_inv.transpose()).diagonal().cwiseSqrt();
        if (known.ok && known_std.maxCoeff() <= p.max_gyro_aided_std_rel * F_s) {
          sf.hard_iron = Ms_inv * known.center;
          sf.hard_iron_std = known_std;
          sf.method = "norm fit, known field (gyro-aided start)";
        } else {
          if (!g.ok || !(std_b.maxCoeff() <= p.max_gyro_aided_std_rel * F_s)) {
            throw Error("hard-iron segment " + std::to_string(k) + " (t " +
                        FormatFixed(sf.t_start_s, 2) + " to " + FormatFixed(sf.t_end_s, 2) +
                        " s) refused: the norm fit is refused (" + sf.norm_fit_refusal +
                        "), so is the known-field norm fit, and the gyro-aided estimate " +
                        (g.ok ? "has a standard error of " + FormatFixed(std_b.maxCoeff(), 3) +
                                    " (at most " + FormatFixed(p.max_gyro_aided_std_rel * F_s, 3) +
                                    " allowed)"
                              : std::string("is singular (rotation about one axis only)")) +
                        "; pass --hard-iron-segments off for one hard iron");
          }
          sf.hard_iron = Ms_inv * g.c;
          sf.hard_iron_std = std_b;
          sf.method = "gyro-aided";
        }
        std::vector<Vec3> dirs;
        for (int i = 0; i < logs[k].size(); ++i) {
          const Vec3 v = A * (logs[k].mag.row(i).transpose() - sf.hard_iron);
          if (v.allFinite() && v.norm() > 0.0) dirs.push_back(v.normalized());
        }
        sf.coverage = DirectionCoverage(dirs);
      }
      std::vector<double> before, after;
      for (int i = s.first; i <= s.last; ++i) {
        const Vec3 m = raw.mag.row(i).transpose();
        if (!m.allFinite()) continue;
        before.push_back(m.norm());
        after.push_back((A * (m - sf.hard_iron)).norm());
        seg_norms->push_back(after.back());
      }
      sf.norm_spread_before = RelativeSpread(before);
      sf.norm_spread_after = RelativeSpread(after);
      segs->push_back(sf);
    }
  };
  // Candidates for the shared soft iron and rotation: the best-determined segment's fit (or the
  // single fit, or the identity) and, where the gyro determines it, the detection frame
  // (GyroAidedFrame, with the field magnitude of the first candidate); the one whose segments
  // leave the smaller norm spread is kept.
  std::vector<MagFit> candidates = {out.shared};
  if (frame_from_gyro) {
    MagFit g = out.shared;
    const Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
    g.soft_iron = svd.matrixV() * svd.singularValues().asDiagonal() * svd.matrixV().transpose();
    g.q_imu_mag = QuatFromMatrix(svd.matrixU() * svd.matrixV().transpose());
    g.warnings.push_back(
        "hard-iron segments: soft iron and rotation to the IMU from the gyro-aided frame (they "
        "left the smaller norm spread); the other figures of this fit are the shared fit's");
    candidates.push_back(g);
  }
  std::vector<double> seg_norms;
  double best_spread = std::numeric_limits<double>::infinity();
  std::string first_refusal;
  for (size_t c = 0; c < candidates.size(); ++c) {
    std::vector<HardIronSegmentFit> segs;
    std::vector<double> norms;
    try {
      fit_all(&candidates[c], &segs, &norms);
    } catch (const Error& e) {
      if (first_refusal.empty()) first_refusal = e.what();
      continue;
    }
    const double spread = RelativeSpread(norms);
    if (spread < best_spread) {
      best_spread = spread;
      out.segments = segs;
      seg_norms = norms;
      out.shared_source =
          c == 0 ? (shared_from_segment ? "segment " + std::to_string(out.shared_segment) +
                                              "'s fit (" + MagFitTypeName(out.shared.type) + ")"
                                        : std::string(single ? "the single fit" : "identity"))
                 : std::string("the gyro-aided frame");
      out.shared = candidates[c];
    }
  }
  if (out.segments.empty()) throw Error(first_refusal);
  const Mat3 A = out.shared.soft_iron;
  const double F_s = out.shared.field_magnitude > 0.0 ? out.shared.field_magnitude : F0;
  if (!shared_from_segment) {
    // The top-level hard iron: the longest segment's.
    int longest = 0;
    for (size_t k = 0; k < kept.size(); ++k) {
      if (kept[k].last - kept[k].first >
          kept[static_cast<size_t>(longest)].last - kept[static_cast<size_t>(longest)].first)
        longest = static_cast<int>(k);
    }
    out.shared_segment = longest;
  }
  out.shared.hard_iron = out.segments[static_cast<size_t>(out.shared_segment)].hard_iron;
  // A transient may be a hard iron seen before with too little rotation to tell by the gyro (the
  // sensor at rest before a magnet is attached or after it is removed): the longest run in it,
  // of at least min_segment_s, that one segment's hard iron explains by the norm becomes a
  // segment with that hard iron; the rest stays transient.
  {
    const size_t fitted = out.segments.size();
    std::vector<std::pair<int, int>> rest;
    for (const auto& tr : transient_idx) {
      int best_len = 0, best_a = 0, best_b = -1;
      size_t best_k = 0;
      for (size_t k = 0; k < fitted; ++k) {
        const Vec3 b = out.segments[k].hard_iron;
        auto ok = [&](int i) {
          const Vec3 m = raw.mag.row(i).transpose();
          return m.allFinite() && std::abs((A * (m - b)).norm() - F_s) <= tau * F_s;
        };
        int run_a = -1, last_ok = -1;
        for (int i = tr.first; i <= tr.second + 1; ++i) {
          const bool good = i <= tr.second && ok(i);
          if (good) {
            if (run_a < 0) run_a = i;
            last_ok = i;
          }
          if (run_a >= 0 && (i > tr.second || (!good && i - last_ok >= lag))) {
            if (last_ok - run_a > best_len) {
              best_len = last_ok - run_a;
              best_a = run_a;
              best_b = last_ok;
              best_k = k;
            }
            run_a = -1;
          }
        }
      }
      if (best_b >= 0 && raw.t[best_b] - raw.t[best_a] >= p.min_segment_s) {
        HardIronSegmentFit sf = out.segments[best_k];
        sf.first = best_a;
        sf.last = best_b;
        sf.t_start_s = raw.t[best_a];
        sf.t_end_s = raw.t[best_b];
        sf.method =
            "as the segment from t " + FormatFixed(out.segments[best_k].t_start_s, 2) + " s (norm)";
        sf.norm_fit_refusal.clear();
        std::vector<double> before, after;
        for (int i = best_a; i <= best_b; ++i) {
          const Vec3 m = raw.mag.row(i).transpose();
          if (!m.allFinite()) continue;
          before.push_back(m.norm());
          after.push_back((A * (m - sf.hard_iron)).norm());
          seg_norms.push_back(after.back());
        }
        sf.norm_spread_before = RelativeSpread(before);
        sf.norm_spread_after = RelativeSpread(after);
        out.segments.push_back(sf);
        if (best_a > tr.first) rest.push_back({tr.first, best_a - 1});
        if (best_b < tr.second) rest.push_back({best_b + 1, tr.second});
      } else {
        rest.push_back(tr);
      }
    }
    transient_idx = rest;
    std::sort(out.segments.begin(), out.segments.end(),
              [](const HardIronSegmentFit& x, const HardIronSegmentFit& y) {
                return x.t_start_s < y.t_start_s;
              });
    // The top-level hard iron (transients, and any sample outside the segments): the one that
    // holds for the longest time over the segments (the sensor's usual state, e.g. without the
    // magnet).
    double longest = -1.0;
    for (size_t k = 0; k < out.segments.size(); ++k) {
      double total = 0.0;
      for (const HardIronSegmentFit& o : out.segments) {
        if (o.hard_iron == out.segments[k].hard_iron) total += o.t_end_s - o.t_start_s;
      }
      if (total > longest) {
        longest = total;
        out.shared_segment = static_cast<int>(k);
      }
    }
    out.shared.hard_iron = out.segments[static_cast<size_t>(out.shared_segment)].hard_iron;
    out.transients.clear();
    for (const auto& tr : transient_idx)
      out.transients.push_back({raw.t[tr.first], raw.t[tr.second]});
  }
  out.norm_spread_segmented = RelativeSpread(seg_norms);
  out.used = true;
  out.why = std::string(single ? "" : "the single fit is refused; ") +
            "the segments lower the norm spread from " +
            FormatFixed(100.0 * out.norm_spread_single, 2) + " % (one hard iron) to " +
            FormatFixed(100.0 * out.norm_spread_segmented, 2) + " %";
  return out;
}

}  // namespace

HardIronSegmentation FitHardIronSegments(const ImuLog& raw, const Vec3& gyr_bias,
                                         const Mat3& gyr_scale, const MagFit* single,
                                         MagFitType type, const MagFitParams& mag_params,
                                         const HardIronSegmentParams& p) {
  io::CheckParams(p, "hard-iron segment params");
  if (!raw.has_mag() || raw.size() < 2) {
    HardIronSegmentation out;
    out.why = "no magnetometer readings";
    return out;
  }
  // Detection in the frame u = R_imu_mag · A · m (IMU frame) the gyro determines (immune to a
  // hard-iron step), else the single fit's, else the magnetometer's own axes (R = I: BROAD's gyro
  // and magnetometer are one chip's).
  Mat3 M =
      single ? Mat3(QuatToMatrix(single->q_imu_mag) * single->soft_iron) : Mat3(Mat3::Identity());
  const double rate = 1.0 / raw.MeanDt();
  const int lag = std::max(1, static_cast<int>(std::lround(p.lag_s * rate)));
  const int win = std::max(4 * lag, static_cast<int>(std::lround(p.window_s * rate)));
  const MatX3 gyr = (raw.gyr.rowwise() - gyr_bias.transpose()) * gyr_scale.transpose();
  Mat3 T;
  bool from_gyro = false;
  // Windows of min_segment_s for the frame: long enough to turn about several axes, and a step
  // spoils only the one it falls in.
  const int frame_win = std::max(win, static_cast<int>(std::lround(p.min_segment_s * rate)));
  if (GyroAidedFrame(IntegrateRotations(raw.t, gyr), raw.mag, frame_win, lag,
                     mag_params.max_condition, &T)) {
    M = T;
    from_gyro = true;
  }
  return SegmentInFrame(raw, gyr_bias, gyr_scale, single, type, mag_params, p, M, from_gyro);
}

}  // namespace mimu::calib
