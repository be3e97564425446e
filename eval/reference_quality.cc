#include "eval/reference_quality.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "core/error.h"
#include "eval/metrics.h"
#include "eval/tables.h"

namespace mimu::eval {
namespace {

/// Ranks 1..n, ties given their mean rank.
std::vector<double> Ranks(const std::vector<double>& x) {
  std::vector<size_t> idx(x.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::sort(idx.begin(), idx.end(), [&](size_t a, size_t b) { return x[a] < x[b]; });
  std::vector<double> r(x.size());
  for (size_t i = 0; i < idx.size();) {
    size_t j = i;
    while (j + 1 < idx.size() && x[idx[j + 1]] == x[idx[i]]) ++j;
    const double mean_rank = 0.5 * static_cast<double>(i + j) + 1.0;
    for (size_t k = i; k <= j; ++k) r[idx[k]] = mean_rank;
    i = j + 1;
  }
  return r;
}

}  // namespace

double SpearmanRho(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) {
    throw Error("Spearman's rho: " + std::to_string(a.size()) + " against " +
                std::to_string(b.size()) + " values");
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (a.size() < 2) return nan;
  const std::vector<double> ra = Ranks(a), rb = Ranks(b);
  const double n = static_cast<double>(a.size());
  const double ma = std::accumulate(ra.begin(), ra.end(), 0.0) / n;
  const double mb = std::accumulate(rb.begin(), rb.end(), 0.0) / n;
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (size_t i = 0; i < ra.size(); ++i) {
    sab += (ra[i] - ma) * (rb[i] - mb);
    saa += (ra[i] - ma) * (ra[i] - ma);
    sbb += (rb[i] - mb) * (rb[i] - mb);
  }
  if (saa == 0.0 || sbb == 0.0) return nan;
  return sab / std::sqrt(saa * sbb);
}

io::BroadTrial WithSmootherReference(const io::BroadTrial& trial, const Trajectory& smoothed) {
  if (smoothed.size() != trial.imu.size()) {
    throw Error(trial.name + ": the smoother's estimate has " + std::to_string(smoothed.size()) +
                " samples, the trial " + std::to_string(trial.imu.size()));
  }
  io::BroadTrial t = trial;
  Trajectory ref;
  ref.t = smoothed.t;
  ref.q_wxyz = smoothed.q_wxyz;
  ref.extra.Set("movement", *trial.reference.extra.Find("movement"));
  t.reference = std::move(ref);
  return t;
}

io::BroadTrial WithAlignedOpticalReference(const io::BroadTrial& trial,
                                           calib::AlignmentResult* alignment,
                                           const Trajectory* world) {
  MocapLog optical;
  optical.t = trial.reference.t;
  optical.q_wxyz = trial.reference.q_wxyz;
  calib::AlignmentResult r;
  try {
    calib::AlignmentParams params;
    if (world != nullptr) params.world_source = calib::WorldSource::kFromTrajectory;
    r = calib::AlignMocap(trial.imu, optical, params, world);
  } catch (const Error& e) {
    throw Error(trial.name + ": aligning the optical reference: " + e.what());
  }
  io::BroadTrial t = trial;
  t.reference.q_wxyz = r.reference.q_wxyz;
  if (alignment) *alignment = std::move(r);
  return t;
}

std::vector<ReferenceQualityRow> CompareReferences(const std::vector<BroadRunResult>& optical,
                                                   const std::vector<BroadRunResult>& smoother,
                                                   bool aligned) {
  if (optical.size() != smoother.size() || optical.empty()) {
    throw Error("reference quality: the optical and smoother runs do not match");
  }
  std::vector<ReferenceQualityRow> rows;
  const size_t nt = optical[0].trials.size();
  for (size_t t = 0; t < nt; ++t) {
    ReferenceQualityRow row;
    row.trial = optical[0].trials[t].name;
    double sum = 0.0, sum_heading = 0.0, sum_inclination = 0.0;
    for (size_t m = 0; m < optical.size(); ++m) {
      const BroadTrialResult& o = optical[m].trials.at(t);
      const BroadTrialResult& s = smoother[m].trials.at(t);
      if (o.name != row.trial || s.name != row.trial) {
        throw Error("reference quality: the runs hold different trials");
      }
      if (aligned && !o.aligned) throw Error("reference quality: no aligned scores");
      const RmseSet& ro = aligned ? o.aligned->all : o.metrics.all;
      const RmseSet& rs = s.metrics.all;
      row.methods.push_back(optical[m].method);
      row.rmse_optical.push_back(ro.total_deg);
      row.rmse_smoother.push_back(rs.total_deg);
      sum += std::abs(ro.total_deg - rs.total_deg);
      sum_heading += std::abs(ro.heading_deg - rs.heading_deg);
      sum_inclination += std::abs(ro.inclination_deg - rs.inclination_deg);
    }
    const double n = static_cast<double>(optical.size());
    row.spearman_rho = SpearmanRho(row.rmse_optical, row.rmse_smoother);
    row.mean_abs_diff_deg = sum / n;
    row.mean_abs_diff_heading_deg = sum_heading / n;
    row.mean_abs_diff_inclination_deg = sum_inclination / n;
    rows.push_back(std::move(row));
  }
  return rows;
}

std::optional<ErrorBlocks> TotalErrorBlocks(const Trajectory& estimate, const Trajectory& reference,
                                            const VecX& mask, int blocks) {
  const int n = reference.size();
  if (estimate.size() != n || (mask.size() != 0 && mask.size() != n)) {
    throw Error("error blocks: the estimate, reference and mask differ in length");
  }
  if (blocks < 2) {
    throw Error("error blocks: need at least 2 blocks, got " + std::to_string(blocks));
  }
  std::vector<int> scored;
  for (int k = 0; k < n; ++k) {
    if (mask.size() != 0 && !(mask[k] != 0.0 && std::isfinite(mask[k]))) continue;
    if (!reference.q_wxyz.row(k).allFinite()) continue;
    scored.push_back(k);
  }
  const size_t m = scored.size();
  if (m < static_cast<size_t>(blocks)) return std::nullopt;
  ErrorBlocks out;
  out.sum_sq.assign(static_cast<size_t>(blocks), 0.0);
  out.count.assign(static_cast<size_t>(blocks), 0);
  for (size_t i = 0; i < m; ++i) {
    const int k = scored[i];
    if (!estimate.q_wxyz.row(k).allFinite()) continue;
    const size_t b = i * static_cast<size_t>(blocks) / m;  // equal counts, in time order
    const double e = ErrorAngles(estimate.q(k), reference.q(k)).total;
    out.sum_sq[b] += e * e;
    ++out.count[b];
  }
  return out;
}

RmseDifference DifferenceOfRmse(const ErrorBlocks& a, const ErrorBlocks& b) {
  const size_t nb = a.sum_sq.size();
  if (b.sum_sq.size() != nb || a.count.size() != nb || b.count.size() != nb || nb < 2) {
    throw Error("RMSE difference: the two estimates' error blocks do not match");
  }
  double sa = 0.0, sb = 0.0;
  int na = 0, nb_samples = 0;
  for (size_t j = 0; j < nb; ++j) {
    sa += a.sum_sq[j];
    sb += b.sum_sq[j];
    na += a.count[j];
    nb_samples += b.count[j];
  }
  // An empty set (an estimate with no finite sample there) has no RMSE: NaN, never ordered.
  auto rmse_deg = [](double sum, int count) {
    return count > 0 ? std::sqrt(sum / count) * kRadToDeg
                     : std::numeric_limits<double>::quiet_NaN();
  };
  RmseDifference r;
  r.diff_deg = rmse_deg(sa, na) - rmse_deg(sb, nb_samples);
  std::vector<double> loo(nb);
  double mean = 0.0;
  for (size_t j = 0; j < nb; ++j) {
    loo[j] = rmse_deg(sa - a.sum_sq[j], na - a.count[j]) -
             rmse_deg(sb - b.sum_sq[j], nb_samples - b.count[j]);
    mean += loo[j] / static_cast<double>(nb);
  }
  double ss = 0.0;
  for (double d : loo) ss += (d - mean) * (d - mean);
  r.se_deg = std::sqrt(static_cast<double>(nb - 1) / static_cast<double>(nb) * ss);
  return r;
}

std::string PairDeterminacyDescription() {
  return "Pairs ordered by trial: the pairs of filters whose difference of total RMSE against the "
         "optical reference exceeds " +
         FormatNumber(kOrderedPairSe, 0) + " jackknife standard errors over " +
         std::to_string(kPairBlocks) +
         " contiguous blocks of the trial, so that the trial itself determines their order; "
         "discordant: the pairs the two references order differently, and of those, the ones "
         "so ordered.";
}

void AddPairDeterminacy(std::vector<ReferenceQualityRow>& rows,
                        const std::map<std::string, std::map<std::string, ErrorBlocks>>& blocks) {
  auto sign = [](double x) { return (x > 0.0) - (x < 0.0); };
  for (ReferenceQualityRow& row : rows) {
    const auto trial = blocks.find(row.trial);
    if (trial == blocks.end()) continue;
    const size_t n = row.methods.size();
    std::vector<const ErrorBlocks*> per_method(n);
    for (size_t i = 0; i < n; ++i) {
      const auto it = trial->second.find(row.methods[i]);
      if (it == trial->second.end()) {
        throw Error(row.trial + ": no error blocks for " + row.methods[i]);
      }
      per_method[i] = &it->second;
    }
    row.pairs_discordant = row.pairs_ordered = row.pairs_discordant_ordered = 0;
    for (size_t i = 0; i < n; ++i) {
      for (size_t j = i + 1; j < n; ++j) {
        const bool discordant = sign(row.rmse_optical[i] - row.rmse_optical[j]) !=
                                sign(row.rmse_smoother[i] - row.rmse_smoother[j]);
        const RmseDifference d = DifferenceOfRmse(*per_method[i], *per_method[j]);
        const bool ordered = std::abs(d.diff_deg) > kOrderedPairSe * d.se_deg;
        row.pairs_discordant += discordant;
        row.pairs_ordered += ordered;
        row.pairs_discordant_ordered += discordant && ordered;
      }
    }
  }
}

std::vector<ReferenceQualityRow> PaperReferenceQuality(const PaperEvaluation& e) {
  std::vector<ReferenceQualityRow> rows;
  if (std::find(e.methods.begin(), e.methods.end(), "smoother") == e.methods.end()) return rows;
  auto max_mean = [](const MeanSd(&a)[3]) { return std::max({a[0].mean, a[1].mean, a[2].mean}); };
  for (const std::string& test : e.tests) {
    ReferenceQualityRow row;
    row.trial = test;
    double sum = 0.0;
    for (const std::string& m : e.methods) {
      const PaperTestSummary* s = e.Find(test, m);
      if (m == "smoother" || s == nullptr) continue;
      row.methods.push_back(m);
      row.rmse_optical.push_back(max_mean(s->rmse_all));
      row.rmse_smoother.push_back(max_mean(s->rmse_vs_smoother));
      sum += std::abs(row.rmse_optical.back() - row.rmse_smoother.back());
    }
    if (row.methods.empty()) continue;
    row.spearman_rho = SpearmanRho(row.rmse_optical, row.rmse_smoother);
    row.mean_abs_diff_deg = sum / static_cast<double>(row.methods.size());
    rows.push_back(std::move(row));
  }
  return rows;
}

std::string FormatReferenceQuality(const std::vector<ReferenceQualityRow>& rows,
                                   const std::string& reference) {
  if (rows.empty()) return "";
  return ReferenceQualityTable(rows, reference).Format();
}

TextTable ReferenceQualityTable(const std::vector<ReferenceQualityRow>& rows,
                                const std::string& reference) {
  if (rows.empty()) return TextTable({"trial", "Spearman rho", "mean |d| [deg]"});
  std::vector<std::string> head = {"trial", "Spearman rho", "mean |d| [deg]"};
  // The heading and inclination parts, when the rows have them (BROAD).
  const bool parts = std::isfinite(rows[0].mean_abs_diff_heading_deg);
  if (parts) {
    head.push_back("|d| heading");
    head.push_back("|d| incl.");
  }
  // Pair determinacy, when computed for some row (AddPairDeterminacy): the mean row then holds
  // the totals over the rows that have it.
  const bool pairs = std::any_of(rows.begin(), rows.end(), [](const ReferenceQualityRow& r) {
    return r.pairs_discordant >= 0;
  });
  if (pairs) {
    head.push_back("pairs ordered by trial");
    head.push_back("discordant");
    head.push_back("discordant ordered");
  }
  for (const std::string& m : rows[0].methods) {
    head.push_back(m + " " + reference);
    head.push_back(m + " smoother");
  }
  TextTable table(head);
  double rho = 0.0, diff = 0.0, diff_heading = 0.0, diff_inclination = 0.0;
  int n_rho = 0, total_pairs = 0, ordered = 0, discordant = 0, discordant_ordered = 0;
  for (const ReferenceQualityRow& r : rows) {
    std::vector<std::string> cells = {r.trial, FormatNumber(r.spearman_rho, 2),
                                      FormatNumber(r.mean_abs_diff_deg, 2)};
    if (parts) {
      cells.push_back(FormatNumber(r.mean_abs_diff_heading_deg, 2));
      cells.push_back(FormatNumber(r.mean_abs_diff_inclination_deg, 2));
      diff_heading += r.mean_abs_diff_heading_deg;
      diff_inclination += r.mean_abs_diff_inclination_deg;
    }
    if (pairs && r.pairs_discordant < 0) {
      cells.insert(cells.end(), {"-", "-", "-"});  // not computed for this trial
    } else if (pairs) {
      const size_t n = r.methods.size();
      cells.push_back(std::to_string(r.pairs_ordered) + "/" + std::to_string(n * (n - 1) / 2));
      cells.push_back(std::to_string(r.pairs_discordant));
      cells.push_back(std::to_string(r.pairs_discordant_ordered));
      total_pairs += static_cast<int>(n * (n - 1) / 2);
      ordered += r.pairs_ordered;
      discordant += r.pairs_discordant;
      discordant_ordered += r.pairs_discordant_ordered;
    }
    for (size_t m = 0; m < r.methods.size(); ++m) {
      cells.push_back(FormatNumber(r.rmse_optical[m], 2));
      cells.push_back(FormatNumber(r.rmse_smoother[m], 2));
    }
    table.AddRow(cells);
    if (std::isfinite(r.spearman_rho)) {
      rho += r.spearman_rho;
      ++n_rho;
    }
    diff += r.mean_abs_diff_deg;
  }
  table.AddSeparator();
  std::vector<std::string> mean = {"mean", FormatNumber(n_rho > 0 ? rho / n_rho : NAN, 2),
                                   FormatNumber(diff / rows.size(), 2)};
  if (parts) {
    mean.push_back(FormatNumber(diff_heading / rows.size(), 2));
    mean.push_back(FormatNumber(diff_inclination / rows.size(), 2));
  }
  if (pairs) {
    mean[0] = "mean (pairs: total)";
    mean.push_back(std::to_string(ordered) + "/" + std::to_string(total_pairs));
    mean.push_back(std::to_string(discordant));
    mean.push_back(std::to_string(discordant_ordered));
  }
  mean.resize(head.size());
  table.AddRow(mean);
  return table;
}

nlohmann::json ToJson(const std::vector<ReferenceQualityRow>& rows) {
  nlohmann::json j = nlohmann::json::array();
  for (const ReferenceQualityRow& r : rows) {
    nlohmann::json m = nlohmann::json::object();
    for (size_t i = 0; i < r.methods.size(); ++i) {
      m[r.methods[i]] = {{"total_rmse_optical_deg", r.rmse_optical[i]},
                         {"total_rmse_smoother_deg", r.rmse_smoother[i]}};
    }
    nlohmann::json row = {{"trial", r.trial},
                          {"spearman_rho", r.spearman_rho},
                          {"mean_abs_diff_deg", r.mean_abs_diff_deg},
                          {"methods", m}};
    if (std::isfinite(r.mean_abs_diff_heading_deg)) {
      row["mean_abs_diff_heading_deg"] = r.mean_abs_diff_heading_deg;
      row["mean_abs_diff_inclination_deg"] = r.mean_abs_diff_inclination_deg;
    }
    if (r.pairs_discordant >= 0) {
      const size_t n = r.methods.size();
      row["pairs"] = n * (n - 1) / 2;
      row["pairs_ordered_by_trial"] = r.pairs_ordered;
      row["pairs_discordant"] = r.pairs_discordant;
      row["pairs_discordant_ordered_by_trial"] = r.pairs_discordant_ordered;
    }
    j.push_back(std::move(row));
  }
  return j;
}

}  // namespace mimu::eval
