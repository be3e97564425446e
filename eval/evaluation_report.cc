#include "eval/evaluation_report.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "core/conventions.h"
#include "core/error.h"
#include "eval/metrics.h"
#include "eval/tables.h"

namespace mimu::eval {
namespace {

using report::Plot;
using report::Section;
using report::Series;

/// A plot id from free text: letters, digits and '_' only.
std::string Id(const std::string& text) {
  std::string out;
  for (char c : text) out += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return out;
}

Plot LinePlot(const std::string& id, const std::string& title, const std::string& ylabel) {
  Plot p;
  p.id = id;
  p.title = title;
  p.xlabel = "time [s]";
  p.ylabel = ylabel;
  return p;
}

std::string TableHtml(const TextTable& t) { return report::HtmlTable(t.Cells()); }

/// One colour per method across every plot of a report (Okabe & Ito's palette); the truth
/// black, anything else grey.
std::string MethodColour(const std::string& method) {
  static const std::map<std::string, std::string> kColours = {
      {"smoother", "#0072B2"}, {"gda", "#D55E00"}, {"iecf", "#009E73"},   {"iecf6", "#56B4E9"},
      {"dlkf", "#CC79A7"},     {"ekf", "#E69F00"}, {"mahony", "#8B4513"}, {"truth", "#000000"}};
  auto it = kColours.find(method);
  return it == kColours.end() ? "#777777" : it->second;
}

/// Binned() with the method's colour.
Series MethodSeries(const std::string& method, const VecX& x, const VecX& y, report::Reduce r) {
  Series s = report::Binned(method, x, y, kReportPoints, r);
  s.colour = MethodColour(method);
  return s;
}

/// Wrapped difference a − b of two angles, deg, in (−180, 180].
double WrappedDiffDeg(double a, double b) { return WrapAngle(a - b) * kRadToDeg; }

/// Grouped bars, one category per trial (or test), one series per method.
Plot Bars(const std::string& id, const std::string& title, const std::string& ylabel,
          const std::vector<std::string>& categories) {
  Plot p;
  p.id = id;
  p.title = title;
  p.ylabel = ylabel;
  p.kind = Plot::Kind::kBars;
  p.categories = categories;
  p.height = 460;
  // Wider with many categories (14 BROAD trials): about 12 px per bar, within the page.
  p.width = std::clamp(static_cast<int>(categories.size()) * 90 + 250, 900, 1150);
  return p;
}

/// Reference-quality scatter: x = RMSE against the first reference, y = against the smoother.
Plot Scatter(const std::string& id, const std::string& title, const std::string& xlabel,
             const std::string& ylabel, const std::vector<ReferenceQualityRow>& rows) {
  Plot p;
  p.id = id;
  p.title = title;
  p.xlabel = xlabel;
  p.ylabel = ylabel;
  p.kind = Plot::Kind::kPoints;
  p.diagonal = true;
  p.width = 700;
  p.height = 520;
  if (rows.empty()) return p;
  for (size_t m = 0; m < rows[0].methods.size(); ++m) {
    Series s;
    s.label = rows[0].methods[m];
    s.colour = MethodColour(s.label);
    for (const ReferenceQualityRow& r : rows) {
      s.x.push_back(r.rmse_optical.at(m));
      s.y.push_back(r.rmse_smoother.at(m));
    }
    p.series.push_back(std::move(s));
  }
  return p;
}

}  // namespace

void BroadReportSeries::Add(const io::BroadTrial& trial, const std::string& method,
                            const Trajectory& estimate) {
  Trial& t = trials_[trial.name];
  const int n = trial.imu.size();
  if (t.field.id.empty() || method == "smoother") {
    const VecX* flags = method == "smoother" ? estimate.extra.Find("mag_disturbed") : nullptr;
    t.field = report::FieldPlot(Id(trial.name) + "_field", trial.name + ": field magnitude and dip",
                                trial.imu, flags ? *flags : VecX(),
                                "smoother: magnetometer rejected", kReportPoints);
  }
  if (t.heading.id.empty()) {
    t.heading = LinePlot(Id(trial.name) + "_heading",
                         trial.name + ": heading error against the optical reference (bin mean)",
                         "heading error [deg]");
    t.inclination =
        LinePlot(Id(trial.name) + "_inclination", trial.name + ": inclination error (bin RMS)",
                 "inclination error [deg]");
  }
  VecX heading(n), inclination(n);
  for (int k = 0; k < n; ++k) {
    if (trial.reference.q_wxyz.row(k).hasNaN() || estimate.q_wxyz.row(k).hasNaN()) {
      heading[k] = inclination[k] = NAN;
      continue;
    }
    const QuatErrorAngles e = ErrorAngles(estimate.q(k), trial.reference.q(k));
    heading[k] = e.heading_signed * kRadToDeg;
    inclination[k] = e.inclination * kRadToDeg;
  }
  t.heading.series.push_back(MethodSeries(method, trial.imu.t, heading, report::Reduce::kMean));
  t.inclination.series.push_back(
      MethodSeries(method, trial.imu.t, inclination, report::Reduce::kRms));
}

std::vector<Section> BroadReportSeries::Sections(const BroadResults& r) const {
  std::vector<Section> out;
  std::vector<std::string> names;
  for (const BroadTrialResult& t : r.runs.at(0).trials) names.push_back(t.name);
  Section summary;
  summary.heading = "Per trial";
  summary.html =
      "<p>Total RMSE (deg) over the movement phase against the optical reference, as given "
      "(no time shift, no heading offset removed).</p>";
  Plot bars = Bars("broad_total", "total RMSE per trial, as given", "total RMSE [deg]", names);
  Plot heading =
      Bars("broad_heading", "heading RMSE per trial, as given", "heading RMSE [deg]", names);
  Plot incl = Bars("broad_inclination", "inclination RMSE per trial, as given",
                   "inclination RMSE [deg]", names);
  for (const BroadRunResult& run : r.runs) {
    Series s, h, i;
    s.label = h.label = i.label = run.method;
    s.colour = h.colour = i.colour = MethodColour(run.method);
    for (const BroadTrialResult& t : run.trials) {
      s.y.push_back(t.metrics.all.total_deg);
      h.y.push_back(t.metrics.all.heading_deg);
      i.y.push_back(t.metrics.all.inclination_deg);
    }
    bars.series.push_back(std::move(s));
    heading.series.push_back(std::move(h));
    incl.series.push_back(std::move(i));
  }
  summary.plots = {bars, heading, incl};
  summary.html_after = TableHtml(BroadComparisonTable(r.runs));
  if (!r.groups.empty()) {
    summary.html_after +=
        "<p>BROAD's groups: mean total RMSE over the group's trials present.</p>" +
        TableHtml(BroadGroupTable(r));
  }
  if (r.runs[0].aligned_mean) {
    summary.html_after +=
        "<p>Aligned: the reference's lag and the constant earth- and sensor-frame rotations "
        "that best fit each estimate removed.</p>" +
        TableHtml(BroadComparisonTable(r.runs, true));
  }
  out.push_back(std::move(summary));
  if (!r.quality.empty()) {
    Section q;
    q.heading = "Reference quality";
    q.html =
        "<p>Each filter's total RMSE against the optical reference (x) and against the "
        "smoother's estimate of the same trial (y), one point per trial; on the diagonal the "
        "smoother scores a filter as the optical system does. Per trial, Spearman's rho of the "
        "two rankings and the mean absolute difference. " +
        PairDeterminacyDescription() + "</p>";
    q.plots.push_back(Scatter("quality_as_given", "optical reference as given",
                              "total RMSE against the optical reference [deg]",
                              "total RMSE against the smoother [deg]", r.quality));
    if (!r.quality_aligned.empty()) {
      q.plots.push_back(Scatter("quality_aligned",
                                "optical reference aligned by the mocap alignment",
                                "total RMSE against the aligned optical reference [deg]",
                                "total RMSE against the smoother [deg]", r.quality_aligned));
    }
    q.html_after = "<p>Optical as given:</p>" + TableHtml(ReferenceQualityTable(r.quality));
    if (!r.quality_aligned.empty()) {
      q.html_after +=
          "<p>Optical aligned:</p>" + TableHtml(ReferenceQualityTable(r.quality_aligned));
    }
    out.push_back(std::move(q));
  }
  for (const std::string& name : names) {
    auto it = trials_.find(name);
    if (it == trials_.end()) continue;
    Section s;
    s.heading = name;
    s.plots = {it->second.field, it->second.heading, it->second.inclination};
    out.push_back(std::move(s));
  }
  return out;
}

void PaperReportSeries::Add(const sim::SimOutput& sim, const std::string& method,
                            const Trajectory& estimate) {
  const std::string test = sim::ScenarioName(sim.scenario);
  auto it = tests_.find(test);
  if (it != tests_.end() && sim.seed > it->second.seed) return;
  if (it != tests_.end() && sim.seed < it->second.seed) {  // runs in parallel come in any order
    tests_.erase(it);
    it = tests_.end();
  }
  Test& t = tests_[test];
  const int n = sim.truth.size();
  const VecX& time = sim.truth.t;
  if (it == tests_.end()) {
    t.seed = sim.seed;
    const VecX* flags = sim.truth.extra.Find("mag_disturbed");
    t.field = report::FieldPlot("test_" + Id(test) + "_field",
                                "test " + test + " (seed " + std::to_string(sim.seed) +
                                    "): field magnitude and dip of the calibrated log",
                                sim.true_calibration.Apply(sim.imu), flags ? *flags : VecX(),
                                "disturbed (simulator truth)", kReportPoints);
    t.yaw = LinePlot("test_" + Id(test) + "_yaw", "test " + test + ": yaw", "yaw [deg]");
    t.yaw_error =
        LinePlot("test_" + Id(test) + "_yaw_error",
                 "test " + test + ": yaw error against the truth (bin mean)", "yaw error [deg]");
    t.tilt_error = LinePlot("test_" + Id(test) + "_tilt_error",
                            "test " + test + ": roll and pitch error, larger of the two (bin RMS)",
                            "error [deg]");
    VecX yaw(n);
    for (int k = 0; k < n; ++k) yaw[k] = QuatToEulerZyx(sim.truth.q(k))[2] * kRadToDeg;
    t.yaw.series.push_back(MethodSeries("truth", time, yaw, report::Reduce::kPick));
  }
  VecX yaw(n), yaw_err(n), tilt_err(n);
  for (int k = 0; k < n; ++k) {
    if (estimate.q_wxyz.row(k).hasNaN()) {
      yaw[k] = yaw_err[k] = tilt_err[k] = NAN;
      continue;
    }
    const Vec3 e = QuatToEulerZyx(estimate.q(k)), r = QuatToEulerZyx(sim.truth.q(k));
    yaw[k] = e[2] * kRadToDeg;
    yaw_err[k] = WrappedDiffDeg(e[2], r[2]);
    tilt_err[k] =
        std::max(std::abs(WrappedDiffDeg(e[0], r[0])), std::abs(WrappedDiffDeg(e[1], r[1])));
  }
  t.yaw.series.push_back(MethodSeries(method, time, yaw, report::Reduce::kPick));
  t.yaw_error.series.push_back(MethodSeries(method, time, yaw_err, report::Reduce::kMean));
  t.tilt_error.series.push_back(MethodSeries(method, time, tilt_err, report::Reduce::kRms));
}

std::vector<Section> PaperReportSeries::Sections(const PaperEvaluation& e) const {
  std::vector<Section> out;
  Section ratings;
  ratings.heading = "Ratings (Table 5)";
  ratings.html = "<p>" + report::Escape(RatingRuleText()) +
                 ", on each test's headline figure (seed means).</p>" +
                 TableHtml(PaperRatingsTable(e));
  // Error bars: mean ± SD over seeds of each run's headline figure.
  Plot bars = Bars("paper_headline", "headline figure per test, mean ± SD over seeds",
                   "headline [deg]", e.tests);
  for (const std::string& m : e.methods) {
    Series s;
    s.label = m;
    s.colour = MethodColour(m);
    for (const std::string& test : e.tests) {
      std::vector<double> v;
      for (const PaperTestResult& r : e.results) {
        if (r.test == test && r.method == m) v.push_back(r.headline_deg);
      }
      const MeanSd ms = MeanAndSd(v);
      s.y.push_back(ms.mean);
      s.err.push_back(std::isfinite(ms.sd) ? ms.sd : 0.0);
    }
    bars.series.push_back(std::move(s));
  }
  ratings.plots.push_back(std::move(bars));
  std::string figures;
  for (const TextTable& t : PaperFiguresTables(e)) figures += TableHtml(t);
  ratings.html_after = "<p>Figures behind the ratings (mean ± SD over seeds, deg):</p>" + figures;
  out.push_back(std::move(ratings));
  const std::vector<ReferenceQualityRow> q = PaperReferenceQuality(e);
  if (!q.empty()) {
    Section s;
    s.heading = "Reference quality";
    s.html =
        "<p>Each filter's max roll/pitch/yaw RMSE (seed means) against the simulator's truth "
        "(x) and against the smoother's estimate of the same logs (y), one point per test.</p>";
    s.plots.push_back(Scatter("paper_quality", "truth against smoother",
                              "max RMSE against the truth [deg]",
                              "max RMSE against the smoother [deg]", q));
    s.html_after = TableHtml(ReferenceQualityTable(q, "truth"));
    out.push_back(std::move(s));
  }
  for (const std::string& test : e.tests) {
    auto it = tests_.find(test);
    if (it == tests_.end()) continue;
    Section s;
    s.heading = "Test " + test + " (seed " + std::to_string(it->second.seed) + ")";
    s.plots = {it->second.field, it->second.yaw, it->second.yaw_error, it->second.tilt_error};
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<Section> TrajectoryReportSections(const Trajectory& tr, const ImuLog& imu,
                                              const nlohmann::json& summary,
                                              const io::CsvTable* covariance) {
  const int n = tr.size();
  if (n != imu.size() || (n > 0 && (tr.t - imu.t).cwiseAbs().maxCoeff() > 1e-6)) {
    throw Error("report: the trajectory (" + std::to_string(n) +
                " rows) is not on the IMU log's timestamps (" + std::to_string(imu.size()) +
                " samples)");
  }
  std::vector<Section> out;
  Section orient;
  orient.heading = "Orientation";
  Plot euler = LinePlot("euler", "Euler angles (ZYX)", "angle [deg]");
  VecX a[3];
  for (auto& v : a) v.resize(n);
  for (int k = 0; k < n; ++k) {
    const Vec3 e = tr.q_wxyz.row(k).hasNaN() ? Vec3::Constant(NAN) : QuatToEulerZyx(tr.q(k));
    for (int i = 0; i < 3; ++i) a[i][k] = e[i] * kRadToDeg;
  }
  const char* names[3] = {"roll", "pitch", "yaw"};
  for (int i = 0; i < 3; ++i) {
    euler.series.push_back(
        report::Binned(names[i], tr.t, a[i], kReportPoints, report::Reduce::kPick));
  }
  orient.plots.push_back(std::move(euler));
  if (covariance != nullptr) {
    const VecX& t = covariance->Require("t");
    Plot sigma =
        LinePlot("sigma", "orientation 1-sigma per earth axis (knot covariance)", "1-sigma [deg]");
    const char* cols[3] = {"cov_xx", "cov_yy", "cov_zz"};
    const char* axes[3] = {"east", "north", "up"};
    for (int i = 0; i < 3; ++i) {
      VecX s = covariance->Require(cols[i]).array().max(0.0).sqrt() * kRadToDeg;
      sigma.series.push_back(report::Binned(axes[i], t, s, kReportPoints, report::Reduce::kMean));
    }
    orient.plots.push_back(std::move(sigma));
  }
  out.push_back(std::move(orient));
  if (tr.has_bias()) {
    Section b;
    b.heading = "Gyroscope bias";
    Plot p = LinePlot("gyro_bias", "estimated gyroscope bias", "bias [deg/s]");
    for (int i = 0; i < 3; ++i) {
      VecX v = tr.gyr_bias.col(i) * kRadToDeg;
      p.series.push_back(report::Binned(std::string("axis ") + "xyz"[i], tr.t, v, kReportPoints,
                                        report::Reduce::kMean));
    }
    b.plots.push_back(std::move(p));
    out.push_back(std::move(b));
  }
  if (imu.has_mag()) {
    Section f;
    f.heading = "Magnetic field and disturbances";
    const VecX* flags = tr.extra.Find("mag_disturbed");
    f.plots.push_back(report::FieldPlot("field", "field magnitude and dip", imu,
                                        flags ? *flags : VecX(), "magnetometer rejected",
                                        kReportPoints));
    Plot fl = LinePlot("flags", "share of samples flagged per bin", "fraction");
    for (const char* c : {"mag_disturbed", "mag_compensated", "acc_disturbed", "rest"}) {
      if (const VecX* v = tr.extra.Find(c)) {
        fl.series.push_back(report::Binned(c, tr.t, *v, kReportPoints, report::Reduce::kMean));
      }
    }
    if (!fl.series.empty()) f.plots.push_back(std::move(fl));
    out.push_back(std::move(f));
  }
  if (summary.is_object()) {
    Section s;
    s.heading = "Summary";
    std::vector<std::vector<std::string>> rows = {{"key", "value"}};
    for (const auto& [k, v] : summary.items()) {
      if (v.is_primitive()) rows.push_back({k, v.dump()});
    }
    s.html = report::HtmlTable(rows);
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace mimu::eval
