#include "smoother/mag_delay.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/conventions.h"
#include "core/signal.h"

namespace mimu::smoother {

MatX3 ShiftMagnetometer(const ImuLog& log, double delay_s) {
  if (delay_s == 0.0) return log.mag;
  const int n = log.size();
  const double* t = log.t.data();
  MatX3 out(n, 3);
  for (int k = 0; k < n; ++k) {
    const double tk = t[k] + delay_s;
    if (tk <= t[0]) {
      out.row(k) = log.mag.row(0);
    } else if (tk >= t[n - 1]) {
      out.row(k) = log.mag.row(n - 1);
    } else {
      // Timestamps need not be uniform: interpolate between the enclosing samples.
      const int i = static_cast<int>(std::upper_bound(t, t + n, tk) - t) - 1;
      const double a = (tk - t[i]) / (t[i + 1] - t[i]);
      out.row(k) = (1.0 - a) * log.mag.row(i) + a * log.mag.row(i + 1);
    }
  }
  return out;
}

MagDelayEstimate EstimateMagDelay(const ImuLog& log, const MagDelayParams& p) {
  MagDelayEstimate est;
  const int n = log.size();
  if (!log.has_mag() || n < 4) return est;
  const double dt = log.MeanDt();
  const int win = std::max(4, static_cast<int>(std::lround(p.window_s / dt)));
  const int half = static_cast<int>(std::ceil(p.max_delay_s / dt));  // range in whole samples
  if (!(half >= 1)) return est;  // no range to search (max_delay_s <= 0)
  // Windows whose field magnitude strays from the log's median are skipped: a disturbance
  // (an attached magnet is a rotating offset in the earth frame) is no place to read timing.
  std::vector<double> norms(n);
  for (int k = 0; k < n; ++k) norms[k] = log.mag.row(k).norm();
  const double median_norm = Median(norms);

  // The orientation is interpolated at the candidate times, not the magnetometer: shifting
  // the noisy samples by interpolation would average neighbours and favour half-sample lags.
  // Each usable window keeps its gyro-only orientation (the toolkit's sequence convention)
  // over the window and a margin of half + 2 samples on both sides.
  const int margin = half + 2;
  const int span = win + 2 * margin;
  std::vector<int> starts;
  std::vector<Quat> q;  // span per usable window; q[w * span + j] belongs to sample w0 − margin + j
  for (int w0 = margin + 1; w0 + win + margin < n; w0 += win) {
    double rate = 0.0;
    for (int k = w0; k < w0 + win; ++k) rate += log.gyr.row(k).norm();
    if (rate / win < p.min_rate) continue;
    bool clean = true;
    for (int k = w0; k < w0 + win && clean; ++k)
      clean = std::abs(norms[k] / median_norm - 1.0) < p.max_norm_deviation;
    if (!clean) continue;
    starts.push_back(w0);
    const int s0 = w0 - margin;
    q.push_back(Quat::Identity());
    for (int j = 1; j < span; ++j) {
      const int s = s0 + j;
      q.push_back(IntegrateGyroStep(q.back(), log.gyr.row(s).transpose(), log.t[s] - log.t[s - 1]));
    }
  }
  est.windows = static_cast<int>(starts.size());
  if (est.windows < p.min_windows) return est;

  // Σ over windows of log(scatter of q(t_k − τ) m_k), for a lag of `c` samples. A window
  // with zero or non-finite scatter counts as 0 for every candidate. Whole-sample lags (most of
  // the candidates) rotate with precomputed matrices; the readings are copied per window so the
  // inner loop reads them contiguously.
  std::vector<Mat3> R(q.size());
  for (size_t j = 0; j < q.size(); ++j) R[j] = q[j].toRotationMatrix();
  std::vector<Vec3> m(starts.size() * win);
  for (size_t w = 0; w < starts.size(); ++w)
    for (int k = 0; k < win; ++k) m[w * win + k] = log.mag.row(starts[w] + k).transpose();
  std::vector<Vec3> mE(win);
  auto total_cost = [&](double c) {
    const bool whole = c == std::floor(c);
    double total = 0.0;
    for (size_t w = 0; w < starts.size(); ++w) {
      const Quat* qw = &q[w * span];
      const Mat3* Rw = &R[w * span];
      const Vec3* mw = &m[w * win];
      Vec3 mean = Vec3::Zero();
      for (int k = 0; k < win; ++k) {
        const double x = margin + k - c;
        const int j0 = static_cast<int>(std::floor(x));
        if (whole) {
          mE[k] = Rw[j0] * mw[k];
        } else {
          // Adjacent samples differ by a small rotation: normalised lerp is slerp to O(angle³).
          const double a = x - j0;
          Quat qk;
          qk.coeffs() = (1.0 - a) * qw[j0].coeffs() + a * qw[j0 + 1].coeffs();
          qk.normalize();
          mE[k] = qk * mw[k];
        }
        mean += mE[k];
      }
      mean /= win;
      double ss = 0.0;
      for (int k = 0; k < win; ++k) ss += (mE[k] - mean).squaredNorm();
      if (ss > 0.0 && std::isfinite(ss)) total += std::log(ss / win);
    }
    return total;
  };
  // Whole samples, then quarter samples around the best, then a parabola (core/signal.h).
  const LagSearch search = MinimizeOverLag(total_cost, half, 0.25);
  est.cost_at_zero = search.cost_at_zero / est.windows;
  est.cost_at_best = search.cost_at_best / est.windows;
  // A minimum at the edge of the range is no estimate.
  if (!search.interior) return est;
  // log-scatter difference ≈ relative scatter difference.
  if (est.cost_at_zero - est.cost_at_best < std::log1p(p.min_improvement) &&
      search.whole_lag != 0) {
    return est;
  }
  est.delay_s = search.lag * dt;
  est.estimated = true;
  return est;
}

}  // namespace mimu::smoother
