#include "eval/reference_quality.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "core/error.h"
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
  for (const std::string& m : rows[0].methods) {
    head.push_back(m + " " + reference);
    head.push_back(m + " smoother");
  }
  TextTable table(head);
  double rho = 0.0, diff = 0.0, diff_heading = 0.0, diff_inclination = 0.0;
  int n_rho = 0;
  for (const ReferenceQualityRow& r : rows) {
    std::vector<std::string> cells = {r.trial, FormatNumber(r.spearman_rho, 2),
                                      FormatNumber(r.mean_abs_diff_deg, 2)};
    if (parts) {
      cells.push_back(FormatNumber(r.mean_abs_diff_heading_deg, 2));
      cells.push_back(FormatNumber(r.mean_abs_diff_inclination_deg, 2));
      diff_heading += r.mean_abs_diff_heading_deg;
      diff_inclination += r.mean_abs_diff_inclination_deg;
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
    j.push_back(std::move(row));
  }
  return j;
}

}  // namespace mimu::eval
