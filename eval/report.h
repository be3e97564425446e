// The HTML report of an evaluation or of one smoothed log (issue 16): one self-contained page
// with plots drawn by gnuplot (its SVG terminal, no JavaScript) embedded inline, and tables.
// The plots follow the paper's figures (Fan, Li, Liu 2018, Figures 8–14): field magnitude and
// dip over time with the rejected stretches shaded, Euler angles and their errors per method,
// error bars per test; and for BROAD per-trial bars and the reference-quality scatter.
//
// gnuplot (Debian's gnuplot-nox) is run once per plot on a temporary data file; a missing or
// failing gnuplot is a mimu::Error naming the plot, never an empty picture.
#ifndef MIMU_EVAL_REPORT_H_
#define MIMU_EVAL_REPORT_H_

#include <string>
#include <utility>
#include <vector>

#include "core/types.h"

namespace mimu::eval::report {

/// One curve, point set or bar series. For bars, y (and err) hold one value per category.
struct Series {
  std::string label;
  std::vector<double> x, y;
  std::vector<double> err;  ///< bars: ± error bar per category (empty: none)
  bool y2 = false;          ///< lines: drawn against the right-hand axis
  std::string colour;       ///< "#rrggbb"; empty: the palette's colour for its position
};

struct Plot {
  enum class Kind { kLines, kPoints, kBars };
  std::string id;  ///< unique within a report: the SVG's id attribute, e.g. "trial07_error"
  std::string title, xlabel, ylabel, y2label;
  Kind kind = Kind::kLines;
  std::vector<Series> series;
  std::vector<std::string> categories;            ///< kBars: one x label per value
  std::vector<std::pair<double, double>> shaded;  ///< kLines: x intervals shaded behind
  std::string shaded_label;                       ///< what the shading means (in the key)
  bool diagonal = false;                          ///< kPoints: the line y = x
  int width = 900, height = 380;

  /// Points drawn (finite y over all series): what "a plot is not empty" means.
  int FinitePoints() const;
};

/// The plot as SVG text (no XML prolog, ready to inline), drawn by gnuplot in a temporary
/// directory. Throws mimu::Error naming the plot when it has no finite point, gnuplot is
/// missing or fails.
std::string RenderSvg(const Plot& plot);

/// A block of the page: heading, free HTML (already escaped), plots, then more HTML.
struct Section {
  std::string heading;
  std::string html;
  std::vector<Plot> plots;
  std::string html_after;
};

/// The page: title, a line saying what produced it, the sections. Plots are rendered here.
std::string ReportHtml(const std::string& title, const std::string& subtitle,
                       const std::vector<Section>& sections);
/// ReportHtml written atomically to `path`.
void WriteReport(const std::string& path, const std::string& title, const std::string& subtitle,
                 const std::vector<Section>& sections);

/// HTML-escapes &, <, >, ".
std::string Escape(const std::string& text);
/// A text table (eval/tables.h TextTable's rows) as an HTML table; first row is the header.
std::string HtmlTable(const std::vector<std::vector<std::string>>& rows);

// ---------------------------------------------------------------------------------------------
// Series helpers shared by the evaluation and `mimu report`.

/// How a bin of consecutive samples becomes one point: mean, RMS (NaN ignored; a bin of NaNs
/// gives NaN), or its first sample (for wrapped angles, where a mean across ±180° is wrong).
enum class Reduce { kMean, kRms, kPick };
/// At most `max_points` (x, y) pairs over equal bins of consecutive samples; x is the bin's
/// centre (kPick: the picked sample's x). max_points >= 2.
Series Binned(const std::string& label, const VecX& x, const VecX& y, int max_points,
              Reduce reduce);

/// Runs of consecutive samples with flag >= 0.5, as [t_first, t_last]; runs closer than
/// `merge_s` are joined and at most `max_intervals` kept (the longest), so that a log with
/// thousands of short rejections still draws.
std::vector<std::pair<double, double>> FlaggedIntervals(const VecX& t, const VecX& flag,
                                                        double merge_s, int max_intervals);

/// Field magnitude (left axis, the log's unit) and dip (right axis, deg: the angle of the field
/// below the horizontal plane, from the accelerometer's up direction) over time, at most
/// `max_points` points, with `flagged` (size n or empty) shaded as `shaded_label`.
Plot FieldPlot(const std::string& id, const std::string& title, const ImuLog& imu,
               const VecX& flagged, const std::string& shaded_label, int max_points = 1500);

}  // namespace mimu::eval::report

#endif  // MIMU_EVAL_REPORT_H_
