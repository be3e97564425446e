// Problem builder and solve of the batch smoother. The only translation unit that instantiates
// the autodiff residuals in smoother/factors.h. Per-knot field helpers are in disturbance.cc,
// per-sample outputs in output.cc.
#include "smoother/smoother.h"

#include <ceres/ceres.h>
#include <ceres/normal_prior.h>
#include <glog/logging.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <sstream>

#include "calib/mag_sphere.h"
#include "core/error.h"
#include "core/signal.h"
#include "filters/filter.h"
#include "smoother/covariance.h"
#include "smoother/disturbance.h"
#include "smoother/factors.h"
#include "smoother/mag_delay.h"
#include "smoother/preintegration.h"
#include "smoother/state.h"

namespace mimu::smoother {
namespace {

using internal::CompensateSegments;
using internal::ComputeKnotField;
using internal::KnotField;
using internal::State;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

/// Knot sample indices: every `interval` samples, and always the last sample.
std::vector<int> KnotIndices(int n, int interval) {
  std::vector<int> k;
  for (int s = 0; s < n - 1; s += interval) k.push_back(s);
  if (k.size() > 1 && n - 1 - k.back() < interval / 2)
    k.back() = n - 1;  // no tiny last gap
  else
    k.push_back(n - 1);
  return k;
}

/// The readings for the sphere fit: a reading is kept when its direction differs by more than
/// 2° from the last one kept, so that a rest (many copies of one direction, which would dilute
/// the coverage and the kept fractions) counts about once; then evenly thinned to at most
/// `max_points`.
std::vector<Vec3> ThinnedByDirection(const MatX3& mag, size_t max_points) {
  const double cos_min = std::cos(2.0 * kDegToRad);
  std::vector<Vec3> pts;
  Vec3 last = Vec3::Zero();
  for (int s = 0; s < mag.rows(); ++s) {
    const Vec3 m = mag.row(s).transpose();
    const double len = m.norm();
    if (!(len > 0.0) || !std::isfinite(len)) continue;
    const Vec3 u = m / len;
    if (!pts.empty() && u.dot(last) > cos_min) continue;
    pts.push_back(m);
    last = u;
  }
  if (pts.size() <= max_points) return pts;
  std::vector<Vec3> out;
  const double step = static_cast<double>(pts.size()) / max_points;
  for (size_t i = 0; i < max_points; ++i) out.push_back(pts[static_cast<size_t>(i * step)]);
  return out;
}

}  // namespace

SmootherResult Smooth(const ImuLog& log_in, const SmootherParams& p) {
  const auto t_start = Clock::now();
  p.Validate("Smooth()");
  log_in.Validate("smoother input");
  if (log_in.size() < 10) {
    throw Error("smoother input: needs at least 10 samples, got " + std::to_string(log_in.size()));
  }
  // Joint hard iron: its start is a sphere fit of the readings (calib/mag_sphere.h), which
  // needs no orientation. Started at zero, a large offset would make the magnitude test reject
  // the knots that could estimate it. Opt-in (mag_auto_hard_iron_rel > 0): the joint estimate
  // is also switched on, unforced, when the fit says the magnetometer is uncalibrated.
  Vec3 hard_iron_start = Vec3::Zero();
  bool hard_iron_auto = false;
  const bool want_mag = p.mag_mode != MagMode::kOff && log_in.has_mag();
  // A joint soft iron implies the joint hard iron.
  const bool force_hard_iron = p.estimate_hard_iron || p.estimate_soft_iron;
  if (want_mag && (force_hard_iron || p.mag_auto_hard_iron_rel > 0.0)) {
    const calib::SphereFit fit = calib::FitSphere(ThinnedByDirection(log_in.mag, 5000));
    // For the automatic switch the fit must hold nearly all readings (90 %) and at least a
    // fifth of them more than the zero-centred sphere does: a calibrated log with a magnet
    // attached for a while gives a compromise between its two spheres, which holds fewer.
    const bool off_centre =
        fit.ok && fit.kept >= 0.9 * fit.finite && fit.kept - fit.kept_at_zero >= 0.2 * fit.finite;
    hard_iron_auto = !force_hard_iron && p.mag_auto_hard_iron_rel > 0.0 && off_centre &&
                     fit.center.norm() > p.mag_auto_hard_iron_rel * fit.radius;
    if ((force_hard_iron && fit.ok) || hard_iron_auto) hard_iron_start = fit.center;
  }
  // Magnetometer latency (smoother/mag_delay.h): read the magnetometer at the gyro's time.
  MagDelayEstimate delay;
  if (want_mag) {
    if (p.estimate_mag_delay) {
      MagDelayParams dp;
      dp.max_delay_s = p.mag_delay_max_s;
      if (hard_iron_start.isZero()) {
        delay = EstimateMagDelay(log_in, dp);
      } else {
        ImuLog corrected = log_in;
        corrected.mag.rowwise() -= hard_iron_start.transpose();
        delay = EstimateMagDelay(corrected, dp);
      }
    } else {
      delay.delay_s = p.mag_delay_s;
    }
  }
  ImuLog delayed;
  if (delay.delay_s != 0.0) {
    delayed = log_in;
    delayed.mag = ShiftMagnetometer(log_in, delay.delay_s);
  }
  const ImuLog& log = delay.delay_s != 0.0 ? delayed : log_in;
  const int n = log.size();
  const double dt = log.MeanDt();
  const double rate = 1.0 / dt;
  const int interval = std::max(1, static_cast<int>(std::lround(rate / p.knot_rate_hz)));
  const std::vector<int> knots = KnotIndices(n, interval);
  const int nk = static_cast<int>(knots.size());
  const int ni = nk - 1;
  const bool use_mag = p.mag_mode != MagMode::kOff && log.has_mag();
  const double t0 = log.t[0];
  const int nseg =
      std::max(1, static_cast<int>(std::floor((log.t[n - 1] - t0) / p.bias_segment_s)) + 1);
  auto seg_of_sample = [&](int s) {
    return std::min(nseg - 1, static_cast<int>(std::floor((log.t[s] - t0) / p.bias_segment_s)));
  };

  // --- Initialisation: an online filter pass gives orientation and bias. ---
  ImuLog init_log = log;
  if (!use_mag) init_log.mag.resize(0, 3);
  if (use_mag) init_log.mag.rowwise() -= hard_iron_start.transpose();
  const Trajectory init = filters::RunFilter(
      filters::DefaultFilterConfig(filters::ParseFilterMethod(p.init_filter)), init_log);
  State st;
  for (int a = 0; a < 3; ++a) st.hard_iron[a] = hard_iron_start[a];
  st.q.resize(4 * nk);
  st.v.assign(3 * nk, 0.0);
  st.b.assign(3 * nseg, 0.0);
  for (int i = 0; i < nk; ++i) st.SetQ(i, init.q(knots[i]));
  if (init.has_bias()) {
    std::vector<int> count(nseg, 0);
    for (int s = 0; s < n; ++s) {
      const int g = seg_of_sample(s);
      for (int a = 0; a < 3; ++a) st.b[3 * g + a] += init.gyr_bias(s, a);
      ++count[g];
    }
    for (int g = 0; g < nseg; ++g)
      for (int a = 0; a < 3; ++a) st.b[3 * g + a] /= std::max(1, count[g]);
  }
  const Vec3 bias_prior_mean = st.B(0);

  std::vector<bool> rest(n, false);
  if (p.use_rest) {
    StaticDetectionParams sp;
    sp.gyr_norm_max_rad_s = p.rest_gyr_threshold;
    sp.acc_var_max_m2_s4 = p.rest_acc_var_max;
    sp.min_duration_s = p.rest_min_duration_s;
    // Erode each interval: the stiff zero-rotation factor must not freeze the slow onset or
    // end of a motion that the thresholds still count as rest.
    const int erode = static_cast<int>(std::lround(p.rest_margin_s / dt));
    for (const SampleInterval& r : DetectStaticIntervals(log, sp)) {
      // (The log's own ends are not motion onsets.)
      const int a = r.begin == 0 ? 0 : r.begin + erode;
      const int b = r.end == n ? n : r.end - erode;
      if (b > a) std::fill(rest.begin() + a, rest.begin() + b, true);
    }
  }

  PreintegrationNoise noise;
  noise.gyr_noise_density = p.gyr_noise_density;
  noise.gyr_rate_error = p.gyr_rate_error;
  noise.acc_noise_density = p.acc_noise_density;
  noise.acc_at_sample_time = p.acc_at_sample_time;

  std::vector<KnotInterval> iv(ni);
  st.knot_seg.assign(ni, -1);
  auto preintegrate_all = [&]() {
    for (int i = 0; i < ni; ++i)
      iv[i] = Preintegrate(log, knots[i], knots[i + 1], st.B(seg_of_sample(knots[i])), noise);
  };
  preintegrate_all();

  // --- Reference field: from the initial window unless given. The magnitude needs no
  // orientation, so a magnitude-only disturbance mask is available before the first solve. ---
  std::vector<bool> mag_bad(ni, false);
  std::vector<double> mag_score(ni, 0.0);  // detector score of each knot (1 = at threshold)
  double F_ref = p.ref_field_magnitude, dip_ref = p.ref_dip_deg * kDegToRad;
  DisturbanceParams dparams;
  dparams.norm_threshold_rel = p.mag_norm_threshold_rel;
  dparams.dip_threshold_rad = p.mag_dip_threshold_deg * kDegToRad;
  dparams.heading_threshold_rad = p.mag_heading_threshold_deg * kDegToRad;
  dparams.hysteresis = p.mag_hysteresis;
  dparams.min_clean_s = p.mag_min_clean_s;
  dparams.margin_s = p.mag_margin_s;
  std::vector<double> knot_t(ni);
  for (int i = 0; i < ni; ++i) knot_t[i] = log.t[knots[i]];
  // Mean gyro rate over each knot's ±1 s neighbourhood: the heading test applies below the
  // heading-check limit.
  std::vector<bool> heading_checked(ni, false);
  {
    std::vector<double> prefix(n + 1, 0.0);
    for (int s = 0; s < n; ++s) prefix[s + 1] = prefix[s] + log.gyr.row(s).norm();
    const int half = std::max(1, static_cast<int>(std::lround(1.0 / dt)));
    for (int i = 0; i < ni; ++i) {
      const int a = std::max(0, knots[i] - half), b = std::min(n, knots[i] + half + 1);
      const double rate_i = (prefix[b] - prefix[a]) / (b - a);
      heading_checked[i] = rate_i < p.mag_heading_check_max_rate;
    }
  }
  std::vector<int> ref_idx;
  for (int i = 0; i < ni; ++i)
    if (knot_t[i] - t0 <= p.ref_window_s) ref_idx.push_back(i);
  if (ref_idx.empty()) ref_idx.push_back(0);
  if (use_mag) {
    KnotField kf = ComputeKnotField(iv, st);
    if (!(F_ref > 0.0)) {
      std::vector<double> w;
      for (int i : ref_idx) w.push_back(kf.norm[i]);
      F_ref = Median(w);
    }
    if (!(dip_ref != 0.0)) {
      std::vector<double> w;
      for (int i : ref_idx) w.push_back(kf.dip[i]);
      dip_ref = Median(w);
    }
    if (!(F_ref > 0.0) || !std::isfinite(F_ref)) {
      std::ostringstream msg;
      msg << "smoother input: the magnetometer reads zero during the reference window (the first "
          << p.ref_window_s << " s): give a log without a magnetometer no mag columns, or set "
          << "mag_mode \"off\"";
      throw Error(msg.str());
    }
    mag_bad = DetectMagDisturbance(knot_t, kf.norm, {}, {}, {}, F_ref, dip_ref, 0.0, dparams);
    st.field[0] = F_ref;
    st.field[1] = dip_ref;
  }

  const Vec3 acc_bias_zero = Vec3::Zero();
  const double mag_sigma = p.mag_noise_rel * (F_ref > 0 ? F_ref : 1.0);
  ceres::EigenQuaternionManifold quat_manifold_storage;
  ceres::EigenQuaternionManifold* const quat_manifold = &quat_manifold_storage;
  std::vector<Mat3> knot_cov;
  SmootherSummary summary;
  summary.knot_interval = interval;
  summary.num_knots = nk;
  ceres::Solver::Summary last;
  double solve_time = 0.0;

  const int outer = std::max(1, p.outer_iterations);
  // Joint hard iron: forced by estimate_hard_iron, or switched on after the first solve when
  // the clean moving knots cover enough field directions in the sensor frame to separate a
  // hard iron from heading and spatial field changes (mag_hard_iron_min_coverage).
  bool hard_iron_on = force_hard_iron || hard_iron_auto;
  double mag_coverage = 0.0;
  // Coverage of the field directions (sensor frame) of the knots that are clean and not at rest.
  auto clean_moving_coverage = [&](int* count = nullptr) {
    std::vector<Vec3> dirs;
    for (int i = 0; i < ni; ++i) {
      if (!mag_bad[i] && !rest[knots[i]]) dirs.push_back(st.KnotMag(iv[i], i).normalized());
    }
    if (count != nullptr) *count = static_cast<int>(dirs.size());
    return calib::DirectionCoverage(dirs);
  };
  // Joint soft iron: asked for by estimate_soft_iron, on only when the knots that are clean by
  // magnitude and not at rest cover enough field directions in the sensor frame
  // (mag_soft_iron_min_coverage; orientation-free, so decided before the first solve): on a
  // static or barely rotating log its 5 parameters would absorb a slow disturbance (simulated
  // test D: yaw 0.02° → 7–9° unguarded, found in review).
  bool soft_iron_on = false;
  if (use_mag && p.estimate_soft_iron) {
    mag_coverage = clean_moving_coverage();
    soft_iron_on = mag_coverage >= p.mag_soft_iron_min_coverage;
  }
  for (int it = 0; it < outer; ++it) {
    if (it > 0) preintegrate_all();  // relinearise the gyro at the current bias
    ceres::Problem::Options popts;
    popts.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(popts);
    for (int i = 0; i < nk; ++i) {
      problem.AddParameterBlock(st.qk(i), 4, quat_manifold);
      problem.AddParameterBlock(st.vk(i), 3);
    }
    for (int g = 0; g < nseg; ++g) problem.AddParameterBlock(st.bs(g), 3);
    const bool estimate_scale = p.gyr_scale_prior_sigma > 0.0;
    if (estimate_scale) {
      problem.AddResidualBlock(ScalePrior::Create(1.0 / p.gyr_scale_prior_sigma), nullptr,
                               st.gyr_scale);
    }
    problem.AddParameterBlock(st.acc_bias, 3);
    if (p.acc_bias_prior_sigma > 0.0) {
      problem.AddResidualBlock(Vec3Prior::Create(acc_bias_zero, 1.0 / p.acc_bias_prior_sigma),
                               nullptr, st.acc_bias);
    } else {
      problem.SetParameterBlockConstant(st.acc_bias);
    }

    const double vel_info_per_s =
        1.0 / (p.velocity_sigma * p.velocity_sigma * p.velocity_corr_time_s);
    for (int i = 0; i < ni; ++i) {
      const int g = seg_of_sample(knots[i]);
      if (estimate_scale) {
        problem.AddResidualBlock(GyroScaleFactor::Create(iv[i]), nullptr, st.qk(i), st.qk(i + 1),
                                 st.bs(g), st.gyr_scale);
      } else {
        problem.AddResidualBlock(GyroFactor::Create(iv[i]), nullptr, st.qk(i), st.qk(i + 1),
                                 st.bs(g));
      }
      problem.AddResidualBlock(VelocityFactor::Create(iv[i]), nullptr, st.qk(i), st.vk(i),
                               st.vk(i + 1), st.acc_bias);
      const double info = std::sqrt(vel_info_per_s * iv[i].dt);
      problem.AddResidualBlock(VelocityPrior::Create(info), new ceres::HuberLoss(p.velocity_huber),
                               st.vk(i));
      bool all_rest = true;
      for (int s = knots[i]; s <= knots[i + 1] && all_rest; ++s) all_rest = rest[s];
      if (all_rest) {
        problem.AddResidualBlock(RestFactor::Create(1.0 / p.rest_sigma), nullptr, st.qk(i),
                                 st.qk(i + 1));
      }
    }
    // Gyro bias: weak prior on the first segment, random walk between segments.
    problem.AddResidualBlock(Vec3Prior::Create(bias_prior_mean, 1.0 / p.gyr_bias_prior_sigma),
                             nullptr, st.bs(0));
    const double rw_sigma = p.gyr_bias_random_walk * std::sqrt(p.bias_segment_s);
    for (int g = 0; g + 1 < nseg; ++g) {
      problem.AddResidualBlock(RandomWalkFactor::Create(1.0 / rw_sigma), nullptr, st.bs(g),
                               st.bs(g + 1));
    }

    int n_mag = 0;
    if (use_mag) {
      problem.AddParameterBlock(st.hard_iron, 3);
      problem.AddParameterBlock(st.soft_iron, 5);
      problem.AddParameterBlock(st.field, 2);
      // The magnetometer noise averages over the samples a knot spans.
      const double mag_info = std::sqrt(static_cast<double>(interval)) / mag_sigma;
      // The full field vector of knot i, with the soft iron outside compensated segments and
      // the knot's own hard iron (a compensated segment's knots with their segment's: with
      // the global one, a re-admitted attached magnet pulled yaw to 9–12° on simulated test
      // A); heading_only wraps it so that it moves only heading.
      auto add_full_vector = [&](int i, double info, bool heading_only) {
        const bool with_soft = soft_iron_on && st.knot_seg[i] < 0;
        ceres::CostFunction* f =
            with_soft ? MagFullSoftFactor::Create(iv[i], info) : MagFullFactor::Create(iv[i], info);
        if (heading_only) f = new HeadingOnlyJacobian(f);
        auto* loss = new ceres::CauchyLoss(p.mag_cauchy);
        if (with_soft) {
          problem.AddResidualBlock(f, loss, st.qk(i), st.field, st.hard_iron, st.soft_iron);
        } else {
          problem.AddResidualBlock(f, loss, st.qk(i), st.field, st.HardIronAt(i));
        }
      };
      for (int i = 0; i < ni; ++i) {
        if (mag_bad[i]) continue;
        ++n_mag;
        if (p.mag_mode == MagMode::kFull) {
          add_full_vector(i, mag_info, false);
        } else {
          const double horiz = F_ref * std::cos(dip_ref);
          // Soft rejection below the threshold: a knot whose field deviates by a fraction s of
          // the threshold counts with information 1/(1 + (k s)²).
          const double soft = 1.0 / std::sqrt(1.0 + std::pow(p.mag_soft_weight * mag_score[i], 2));
          if (hard_iron_on && st.knot_seg[i] < 0) {
            // With the joint hard iron, the full field vector against the tilt that gyro and
            // accelerometer give, still wrapped so that it moves only heading: the hard iron
            // and the field (magnitude and dip) see all three components, roll and pitch none.
            // Heading residuals plus the magnitude (sphere-fit) residual of slow knots, which
            // this replaced, leave the hard iron to trade against heading: forced on BROAD's 14
            // files, mean total 2.28° then, 1.54° now; phone trial 27 4.61° then, 2.12° now.
            add_full_vector(i, mag_info * soft, true);
            continue;
          }
          problem.AddResidualBlock(
              new HeadingOnlyJacobian(MagHeadingFactor::Create(iv[i], mag_info * horiz * soft)),
              new ceres::CauchyLoss(p.mag_cauchy), st.qk(i), st.HardIronAt(i));
          if (st.knot_seg[i] >= 0) {
            problem.AddResidualBlock(MagNormFactor::Create(iv[i], mag_info),
                                     new ceres::CauchyLoss(p.mag_cauchy), st.field,
                                     st.HardIronAt(i));
          }
        }
      }
      // Segment hard irons: a weak prior at their least-squares start keeps them regular.
      for (size_t g = 0; 3 * g < st.seg_hi.size(); ++g) {
        double* h = &st.seg_hi[3 * g];
        problem.AddResidualBlock(
            Vec3Prior::Create(Vec3(h[0], h[1], h[2]), 1.0 / (p.mag_hard_iron_prior_rel * F_ref)),
            nullptr, h);
      }
      if (hard_iron_on && n_mag > 0) {
        // Centred on the sphere-fit start (zero without one), like the segment hard irons.
        problem.AddResidualBlock(
            Vec3Prior::Create(hard_iron_start, 1.0 / (p.mag_hard_iron_prior_rel * F_ref)), nullptr,
            st.hard_iron);
      } else {
        problem.SetParameterBlockConstant(st.hard_iron);
      }
      if (soft_iron_on && n_mag > 0) {
        const Eigen::Matrix<double, 5, 5> info =
            Eigen::Matrix<double, 5, 5>::Identity() / p.mag_soft_iron_prior_sigma;
        problem.AddResidualBlock(new ceres::NormalPrior(info, Eigen::Matrix<double, 5, 1>::Zero()),
                                 nullptr, st.soft_iron);
      } else {
        problem.SetParameterBlockConstant(st.soft_iron);
      }
      const bool field_free =
          p.mag_mode == MagMode::kFull || (hard_iron_on && p.mag_mode != MagMode::kOff);
      if (field_free && n_mag > 0) {
        problem.SetParameterLowerBound(st.field, 0, 1e-6 * F_ref);
      } else {
        problem.SetParameterBlockConstant(st.field);
      }
    }
    if (!use_mag || n_mag == 0) {
      // 6-axis gauge: pin the heading of the first knot.
      problem.AddResidualBlock(HeadingGauge::Create(st.Q(0), 1e3), nullptr, st.qk(0));
    }

    ceres::Solver::Options opts;
    opts.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    opts.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
    opts.num_threads = p.num_threads;
    // The first solve only feeds the disturbance detector: a few iterations suffice.
    opts.max_num_iterations =
        it + 1 < outer ? std::min(p.max_iterations, p.detection_iterations) : p.max_iterations;
    opts.minimizer_progress_to_stdout = p.verbose;
    opts.function_tolerance = 1e-7;
    // Every solve starts near its optimum (a filter pass, then the previous solve), so LM may
    // take full Gauss-Newton steps from the start: on BROAD this halved the iterations
    // (19 → 7–13 per trial) at identical results.
    opts.initial_trust_region_radius = 1e8;
    const auto ts = Clock::now();
    ceres::Solve(opts, &problem, &last);
    solve_time += Seconds(ts, Clock::now());
    if (it == 0) summary.initial_cost = last.initial_cost;
    summary.iterations += static_cast<int>(last.iterations.size());
    if (p.verbose) LOG(INFO) << last.FullReport();
    if (!last.IsSolutionUsable()) break;

    if (p.compute_covariance && it + 1 == outer) {
      // Marginal covariance of each knot's orientation error, by selected inversion
      // (smoother/covariance.h; linear in the length, where ceres::Covariance is quadratic).
      // It is in the manifold's tangent space, δ with Plus(q, δ) = [sin|δ| δ/|δ|, cos|δ|] ⊗ q,
      // a rotation of 2δ in the earth frame, so the rotation-vector covariance is 4 Σ_δ.
      std::vector<double*> blocks(nk);
      for (int i = 0; i < nk; ++i) blocks[i] = st.qk(i);
      if (internal::TangentCovariances(&problem, blocks, p.num_threads, &knot_cov)) {
        for (Mat3& c : knot_cov) c *= 4.0;
      } else {
        LOG(WARNING) << "smoother: orientation covariance is not available (the problem is "
                        "rank-deficient or could not be evaluated)";
      }
    }

    // Disturbance detection against the reference, with the current orientation.
    if (use_mag && it + 1 < outer) {
      const KnotField kf = ComputeKnotField(iv, st);
      std::vector<double> hw, nw, dw;
      for (int i : ref_idx) {
        hw.push_back(kf.heading[i]);
        nw.push_back(kf.norm[i]);
        dw.push_back(kf.dip[i]);
      }
      const double heading_ref = Median(hw);
      if (!force_hard_iron && !hard_iron_auto && p.mag_hard_iron_min_coverage > 0.0 && it == 0) {
        int count = 0;
        mag_coverage = clean_moving_coverage(&count);
        hard_iron_on = mag_coverage >= p.mag_hard_iron_min_coverage;
        if (p.verbose) {
          LOG(INFO) << "field-direction coverage " << mag_coverage << " over " << count
                    << " clean moving knots: joint hard iron " << (hard_iron_on ? "on" : "off");
        }
      }
      // Re-read the reference in the reference window with the solved orientation (the dip
      // was first read with the initialisation filter's) and, with a joint hard iron, the
      // corrected field.
      if (!(p.ref_field_magnitude > 0.0)) F_ref = Median(nw);
      if (p.ref_dip_deg == 0.0) dip_ref = Median(dw);
      if (p.mag_mode != MagMode::kFull && !hard_iron_on) {
        // The field block is not estimated in this mode: it carries the reference.
        st.field[0] = F_ref;
        st.field[1] = dip_ref;
      }
      mag_bad = DetectMagDisturbance(knot_t, kf.norm, kf.dip, kf.heading, heading_checked, F_ref,
                                     dip_ref, heading_ref, dparams, &mag_score);
      if (p.mag_segment_hard_iron) {
        const Vec3 h_E = QuatFromYaw(-heading_ref) *
                         Vec3(0.0, F_ref * std::cos(dip_ref), -F_ref * std::sin(dip_ref));
        CompensateSegments(iv, knot_t, h_E, p, &mag_bad, &st);
      }
      if (p.verbose) {
        std::vector<double> dn, dd, dh;
        for (int i = 0; i < ni; ++i) {
          dn.push_back(std::abs(kf.norm[i] / F_ref - 1));
          dd.push_back(std::abs(kf.dip[i] - dip_ref) * kRadToDeg);
          dh.push_back(std::abs(WrapAngle(kf.heading[i] - heading_ref)) * kRadToDeg);
        }
        auto pct = [](std::vector<double> x, double q) {
          std::sort(x.begin(), x.end());
          return x[static_cast<size_t>(q * (x.size() - 1))];
        };
        LOG(INFO) << "F_ref " << F_ref << " dip_ref " << dip_ref * kRadToDeg << " head_ref "
                  << heading_ref * kRadToDeg << " | norm dev p50 " << pct(dn, 0.5) << " p90 "
                  << pct(dn, 0.9) << " | dip dev p50 " << pct(dd, 0.5) << " p90 " << pct(dd, 0.9)
                  << " | head dev p50 " << pct(dh, 0.5) << " p90 " << pct(dh, 0.9);
      }
    }
  }

  // --- Outputs at every sample (smoother/output.cc). ---
  SmootherResult result;
  std::vector<int> knot_bias_seg(ni);
  for (int i = 0; i < ni; ++i) knot_bias_seg[i] = seg_of_sample(knots[i]);
  result.trajectory =
      internal::SampleTrajectory(log, knots, knot_bias_seg, st, use_mag, mag_bad, rest,
                                 p.acc_disturbance_threshold, &summary.acc_disturbed_fraction);
  const VecX& mag_dist = *result.trajectory.extra.Find("mag_disturbed");
  const VecX& rest_col = *result.trajectory.extra.Find("rest");
  const Mat3 scale = st.GyrScale();

  summary.usable = last.IsSolutionUsable();
  summary.final_cost = last.final_cost;
  summary.solve_time_s = solve_time;
  summary.field_magnitude = use_mag ? st.field[0] : 0.0;
  summary.dip_deg = use_mag ? st.field[1] * kRadToDeg : 0.0;
  summary.hard_iron = st.HardIron();
  summary.hard_iron_estimated = hard_iron_on && use_mag;
  summary.hard_iron_start = hard_iron_start;
  summary.hard_iron_auto = hard_iron_auto;
  summary.soft_iron = st.SoftIron();
  summary.soft_iron_estimated = soft_iron_on;
  summary.mag_direction_coverage = mag_coverage;
  summary.acc_bias = st.AccBias();
  summary.gyr_scale = scale;
  summary.mag_rejected_fraction = use_mag ? mag_dist.mean() : 0.0;
  summary.rest_fraction = rest_col.mean();
  summary.brief_report = last.BriefReport();
  summary.mag_delay_s = delay.delay_s;
  summary.mag_delay_estimated = delay.estimated;
  if (!summary.usable) {
    throw Error("smoother: Ceres found no usable solution: " + summary.brief_report);
  }

  result.knot_t.resize(nk);
  for (int i = 0; i < nk; ++i) result.knot_t[i] = log.t[knots[i]];
  result.knot_covariance = std::move(knot_cov);
  summary.total_time_s = Seconds(t_start, Clock::now());
  result.summary = summary;
  return result;
}

}  // namespace mimu::smoother
