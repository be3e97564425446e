// The Ceres problem of the smoother and its solve: the only translation unit that instantiates
// the autodiff residuals of smoother/factors.h (they compile slowly). The order in which blocks
// and residuals are added fixes the problem's layout, so it is kept stable: a reordering
// changes results in the last digits.
#include <ceres/normal_prior.h>
#include <glog/logging.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include "smoother/covariance.h"
#include "smoother/factors.h"
#include "smoother/stages.h"

namespace mimu::smoother::internal {
namespace {

/// Stiffness of the 6-axis heading gauge at the first knot (information, 1/rad).
constexpr double kHeadingGaugeInfo = 1e3;
/// Lower bound of the estimated field magnitude, relative to the reference.
constexpr double kMinFieldRel = 1e-6;
/// Ceres' function tolerance (its default): a step changing the cost by less than this,
/// relative, ends a solve. 1e-7 took 1–6 more iterations per BROAD trial for RMSE changes below
/// 5e-5° (docs/tuning.md).
constexpr double kFunctionTolerance = 1e-6;
/// A rejected step whose predicted decrease is below this many function tolerances (relative to
/// the cost) ends a solve (StallTerminator).
constexpr double kStallToleranceFactor = 10.0;

/// Ends a solve successfully at a rejected step that the LM model predicted to gain less than
/// kStallToleranceFactor function tolerances. The heading-only magnetometer Jacobians
/// (HeadingOnlyJacobian) are not the residuals' true derivatives, so near the optimum the model
/// is wrong at that scale: the steps fail (tr_ratio < 0) and LM shrinks the radius, many times,
/// until one candidate changes the cost by less than the function tolerance and the solve ends
/// anyway, at practically the same state (trial 07: 7 of 10 iterations, docs/tuning.md). Ceres
/// keeps the last accepted state; the summary's termination is USER_SUCCESS.
class StallTerminator : public ceres::IterationCallback {
 public:
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (s.iteration == 0 || !s.step_is_valid || s.step_is_successful || s.relative_decrease == 0.0)
      return ceres::SOLVER_CONTINUE;
    // relative_decrease is the actual over the predicted cost change.
    const double predicted = s.cost_change / s.relative_decrease;
    return std::abs(predicted) <= kStallToleranceFactor * kFunctionTolerance * s.cost
               ? ceres::SOLVER_TERMINATE_SUCCESSFULLY
               : ceres::SOLVER_CONTINUE;
  }
};

/// The problem while it is built: parameter blocks and their settings go to Ceres at once,
/// residual blocks are gathered and added in the same order by Finish(), so the problem's layout
/// (and every result) is the one of adding them directly. Ceres allocates each residual block's
/// bookkeeping as it is added; added together, those small allocations lie next to each other
/// instead of each between its cost function's and the next, and Ceres' passes over them (every
/// solve's preprocessing and Jacobian layout, each evaluation) stay in fewer cache lines: on 4×
/// trial 07 build 0.082 → 0.069 s and solve 0.47 → 0.45 s, the 1× run unchanged
/// (docs/tuning.md).
class ProblemBuilder {
 public:
  ProblemBuilder(int expected_residuals, ceres::Problem* problem) : problem_(problem) {
    pending_.reserve(expected_residuals);
  }
  ceres::Problem& problem() { return *problem_; }
  template <class... Blocks>
  void AddResidual(ceres::CostFunction* f, ceres::LossFunction* loss, Blocks*... blocks) {
    static_assert(sizeof...(Blocks) <= 4, "at most four parameter blocks per residual");
    pending_.push_back({f, loss, {blocks...}, static_cast<int>(sizeof...(Blocks))});
  }
  void Finish() {
    for (const Pending& r : pending_) {
      problem_->AddResidualBlock(r.cost, r.loss, r.blocks.data(), r.num_blocks);
    }
    pending_.clear();
  }

 private:
  struct Pending {
    ceres::CostFunction* cost;
    ceres::LossFunction* loss;
    std::array<double*, 4> blocks;
    int num_blocks;
  };
  ceres::Problem* problem_;
  std::vector<Pending> pending_;
};

/// Gyro and accelerometer factors, velocity prior and rest between the knots, and the gyro
/// bias's prior and random walk.
void AddInertialFactors(Context* c, ProblemBuilder* b) {
  const SmootherParams& p = c->p;
  State& st = c->st;
  const bool estimate_scale = p.gyroscope.scale_prior_sigma.has_value();
  if (estimate_scale) {
    // Added here, where its prior was once added directly: the blocks' order is the layout.
    b->problem().AddParameterBlock(st.gyr_scale, 9);
    b->AddResidual(ScalePrior::Create(1.0 / *p.gyroscope.scale_prior_sigma), nullptr, st.gyr_scale);
  }
  b->problem().AddParameterBlock(st.acc_bias, 3);
  if (p.accelerometer.bias_prior_sigma) {
    b->AddResidual(Vec3Prior::Create(Vec3::Zero(), 1.0 / *p.accelerometer.bias_prior_sigma),
                   nullptr, st.acc_bias);
  } else {
    b->problem().SetParameterBlockConstant(st.acc_bias);
  }
  const VelocityPriorParams& vp = p.velocity;
  // One loss for every velocity prior: losses are stateless, and the problem deletes a shared
  // one once (a loss per residual was a third of the problem's allocations).
  ceres::LossFunction* const vel_loss = c->ni > 0 ? new ceres::HuberLoss(vp.huber) : nullptr;
  const double vel_info_per_s = 1.0 / (vp.sigma * vp.sigma * vp.corr_time_s);
  for (int i = 0; i < c->ni; ++i) {
    const KnotInterval& k = c->iv[i];
    double* bias = st.bs(c->knot_bias_seg[i]);
    if (estimate_scale) {
      b->AddResidual(GyroScaleFactor::Create(k), nullptr, st.qk(i), st.qk(i + 1), bias,
                     st.gyr_scale);
    } else {
      b->AddResidual(GyroFactor::Create(k), nullptr, st.qk(i), st.qk(i + 1), bias);
    }
    b->AddResidual(VelocityFactor::Create(k), nullptr, st.qk(i), st.vk(i), st.vk(i + 1),
                   st.acc_bias);
    b->AddResidual(VelocityPrior::Create(std::sqrt(vel_info_per_s * k.dt)), vel_loss, st.vk(i));
    bool all_rest = true;
    for (int s = c->knots[i]; s <= c->knots[i + 1] && all_rest; ++s) all_rest = c->rest[s];
    if (all_rest) {
      b->AddResidual(RestFactor::Create(1.0 / p.rest.sigma), nullptr, st.qk(i), st.qk(i + 1));
    }
  }
  // Gyro bias: weak prior on the first segment, random walk between segments.
  b->AddResidual(Vec3Prior::Create(c->bias_prior_mean, 1.0 / p.gyroscope.bias_prior_sigma), nullptr,
                 st.bs(0));
  const double rw_sigma = p.gyroscope.bias_random_walk * std::sqrt(p.bias_segment_s);
  for (int g = 0; g + 1 < c->nseg; ++g) {
    b->AddResidual(RandomWalkFactor::Create(1.0 / rw_sigma), nullptr, st.bs(g), st.bs(g + 1));
  }
}

/// What a full-field-vector residual may move: every orientation component, or heading only
/// (HeadingOnlyJacobian: roll and pitch never see the magnetometer).
enum class FieldAction { kAllAxes, kHeadingOnly };

/// The magnetometer residuals' Cauchy loss, made on first use and shared by all of them, as the
/// velocity priors' Huber loss is (the problem takes it over with its first residual).
class SharedCauchy {
 public:
  explicit SharedCauchy(double scale) : scale_(scale) {}
  ceres::LossFunction* Get() {
    if (loss_ == nullptr) loss_ = new ceres::CauchyLoss(scale_);
    return loss_;
  }

 private:
  double scale_;
  ceres::LossFunction* loss_ = nullptr;
};

/// The full field vector of knot i, with the soft iron outside compensated segments and the
/// knot's own hard iron (a compensated segment's knots with their segment's: with the global
/// one, a re-admitted attached magnet pulled yaw to 9–12° on simulated test A).
void AddFullVector(Context* c, int i, double info, FieldAction action, SharedCauchy* cauchy,
                   ProblemBuilder* b) {
  State& st = c->st;
  const bool with_soft = c->soft_iron_on && st.knot_seg[i] < 0;
  ceres::CostFunction* f =
      with_soft ? MagFullSoftFactor::Create(c->iv[i], info) : MagFullFactor::Create(c->iv[i], info);
  if (action == FieldAction::kHeadingOnly) f = new HeadingOnlyJacobian(f);
  ceres::LossFunction* loss = cauchy->Get();
  if (with_soft) {
    b->AddResidual(f, loss, st.qk(i), st.field, st.hard_iron, st.soft_iron);
  } else {
    b->AddResidual(f, loss, st.qk(i), st.field, st.HardIronAt(i));
  }
}

/// One magnetometer residual per clean knot; returns how many.
int AddMagFactors(Context* c, ProblemBuilder* b) {
  const MagnetometerParams& m = c->p.magnetometer;
  State& st = c->st;
  // The magnetometer noise averages over the samples a knot spans.
  const double mag_info = std::sqrt(static_cast<double>(c->interval)) / c->mag_sigma;
  SharedCauchy cauchy(m.cauchy);
  int n_mag = 0;
  for (int i = 0; i < c->ni; ++i) {
    if (c->mag_bad[i]) continue;
    ++n_mag;
    if (m.mode == MagMode::kFull) {
      AddFullVector(c, i, mag_info, FieldAction::kAllAxes, &cauchy, b);
      continue;
    }
    // Soft rejection below the threshold: a knot whose field deviates by a fraction s of the
    // threshold counts with information 1/(1 + (k s)²).
    const double soft =
        1.0 / std::sqrt(1.0 + std::pow(m.disturbance.soft_weight * c->mag_score[i], 2));
    if (c->hard_iron_on && st.knot_seg[i] < 0) {
      // With the joint hard iron, the full field vector against the tilt that gyro and
      // accelerometer give, still wrapped so that it moves only heading: the hard iron and the
      // field (magnitude and dip) see all three components, roll and pitch none.
      AddFullVector(c, i, mag_info * soft, FieldAction::kHeadingOnly, &cauchy, b);
      continue;
    }
    const double horiz = c->F_ref * std::cos(c->dip_ref);
    b->AddResidual(
        new HeadingOnlyJacobian(MagHeadingFactor::Create(c->iv[i], mag_info * horiz * soft)),
        cauchy.Get(), st.qk(i), st.HardIronAt(i));
    if (st.knot_seg[i] >= 0) {
      b->AddResidual(MagNormFactor::Create(c->iv[i], mag_info), cauchy.Get(), st.field,
                     st.HardIronAt(i));
    }
  }
  return n_mag;
}

/// Priors of the magnetometer's calibration blocks, or the blocks held constant.
void AddMagPriors(Context* c, int n_mag, ProblemBuilder* b) {
  const MagnetometerParams& m = c->p.magnetometer;
  State& st = c->st;
  const double hi_sigma = m.hard_iron.prior_rel * c->F_ref;
  // Segment hard irons: a weak prior at their least-squares start keeps them regular.
  for (size_t g = 0; 3 * g < st.seg_hi.size(); ++g) {
    double* h = &st.seg_hi[3 * g];
    b->AddResidual(Vec3Prior::Create(Vec3(h[0], h[1], h[2]), 1.0 / hi_sigma), nullptr, h);
  }
  if (c->hard_iron_on && n_mag > 0) {
    // Centred on the sphere-fit start (zero without one), like the segment hard irons.
    b->AddResidual(Vec3Prior::Create(c->hard_iron_start, 1.0 / hi_sigma), nullptr, st.hard_iron);
  } else {
    b->problem().SetParameterBlockConstant(st.hard_iron);
  }
  if (c->soft_iron_on && n_mag > 0) {
    const Eigen::Matrix<double, 5, 5> info =
        Eigen::Matrix<double, 5, 5>::Identity() / m.soft_iron.prior_sigma;
    b->AddResidual(new ceres::NormalPrior(info, Eigen::Matrix<double, 5, 1>::Zero()), nullptr,
                   st.soft_iron);
  } else {
    b->problem().SetParameterBlockConstant(st.soft_iron);
  }
  const bool field_free = m.mode == MagMode::kFull || (c->hard_iron_on && m.mode != MagMode::kOff);
  if (field_free && n_mag > 0) {
    b->problem().SetParameterLowerBound(st.field, 0, kMinFieldRel * c->F_ref);
  } else {
    b->problem().SetParameterBlockConstant(st.field);
  }
}

double Seconds(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

}  // namespace

void BuildProblem(Context* c, ceres::Problem* problem) {
  State& st = c->st;
  for (int i = 0; i < c->nk; ++i) {
    problem->AddParameterBlock(st.qk(i), 4, &c->quat_manifold);
    problem->AddParameterBlock(st.vk(i), 3);
  }
  for (int g = 0; g < c->nseg; ++g) problem->AddParameterBlock(st.bs(g), 3);
  // Residuals per knot interval: gyro, velocity, velocity prior, rest, two magnetometer.
  ProblemBuilder b(6 * c->ni + c->nseg + 8, problem);
  AddInertialFactors(c, &b);
  int n_mag = 0;
  if (c->use_mag) {
    problem->AddParameterBlock(st.hard_iron, 3);
    problem->AddParameterBlock(st.soft_iron, 5);
    problem->AddParameterBlock(st.field, 2);
    n_mag = AddMagFactors(c, &b);
    AddMagPriors(c, n_mag, &b);
  }
  if (!c->use_mag || n_mag == 0) {
    // 6-axis gauge: pin the heading of the first knot.
    b.AddResidual(HeadingGauge::Create(st.Q(0), kHeadingGaugeInfo), nullptr, st.qk(0));
  }
  b.Finish();
}

OwnedProblem NewProblem() {
  ceres::Problem::Options o;
  o.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  o.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  return OwnedProblem(new ceres::Problem(o));
}

void ProblemDeleter::operator()(ceres::Problem* problem) const {
  std::vector<ceres::ResidualBlockId> ids;
  problem->GetResidualBlocks(&ids);
  std::vector<std::unique_ptr<const ceres::CostFunction>> costs;
  costs.reserve(ids.size());
  std::vector<const ceres::LossFunction*> losses;  // a few, each shared by many residuals
  for (ceres::ResidualBlockId id : ids) {
    costs.emplace_back(problem->GetCostFunctionForResidualBlock(id));
    const ceres::LossFunction* loss = problem->GetLossFunctionForResidualBlock(id);
    if (loss != nullptr && std::find(losses.begin(), losses.end(), loss) == losses.end()) {
      losses.push_back(loss);
    }
  }
  delete problem;
  for (const ceres::LossFunction* loss : losses) delete loss;
}

void SolveProblem(int it, Context* c, ceres::Problem* problem) {
  const SolverParams& sp = c->p.solver;
  const bool last_solve = it + 1 == sp.outer_iterations;
  ceres::Solver::Options opts;
  opts.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  opts.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  opts.num_threads = sp.num_threads;
  // The solves before the last only feed the disturbance detector.
  opts.max_num_iterations =
      last_solve ? sp.max_iterations : std::min(sp.max_iterations, sp.detection_iterations);
  opts.minimizer_progress_to_stdout = sp.verbose;
  opts.function_tolerance = kFunctionTolerance;
  StallTerminator stall;
  opts.callbacks.push_back(&stall);
  // Every solve starts near its optimum (a filter pass, then the previous solve), so LM may
  // take full Gauss-Newton steps from the start (halves the iterations at identical results).
  opts.initial_trust_region_radius = 1e8;
  const auto ts = std::chrono::steady_clock::now();
  ceres::Solve(opts, problem, &c->last);
  c->solve_time_s += Seconds(ts, std::chrono::steady_clock::now());
  if (it == 0) c->initial_cost = c->last.initial_cost;
  c->iterations += static_cast<int>(c->last.iterations.size());
  if (sp.verbose) LOG(INFO) << c->last.FullReport();
  if (!c->last.IsSolutionUsable() || !last_solve || !c->p.compute_covariance) return;
  // Marginal covariance of each knot's orientation error, by selected inversion
  // (smoother/covariance.h; linear in the length, where ceres::Covariance is quadratic). It is
  // in the manifold's tangent space, δ with Plus(q, δ) = [sin|δ| δ/|δ|, cos|δ|] ⊗ q, a rotation
  // of 2δ in the earth frame, so the rotation-vector covariance is 4 Σ_δ.
  std::vector<double*> blocks(c->nk);
  for (int i = 0; i < c->nk; ++i) blocks[i] = c->st.qk(i);
  if (TangentCovariances(problem, blocks, sp.num_threads, &c->knot_cov)) {
    for (Mat3& cov : c->knot_cov) cov *= 4.0;
  } else {
    LOG(WARNING) << "smoother: orientation covariance is not available (the problem is "
                    "rank-deficient or could not be evaluated)";
  }
}

}  // namespace mimu::smoother::internal
