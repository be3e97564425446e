// Text and JSON presentation of scores: fixed-width tables for terminals and logs, JSON for
// machines. Formatting only; nothing here computes a metric.
#ifndef MIMU_EVAL_TABLES_H_
#define MIMU_EVAL_TABLES_H_

#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "eval/broad_runner.h"
#include "eval/metrics.h"

namespace mimu::eval {

/// A fixed-width text table. The first column is left-aligned (labels), the others
/// right-aligned (numbers); columns are separated by two spaces and the header is underlined.
class TextTable {
 public:
  explicit TextTable(std::vector<std::string> header);
  /// A row of cells; fewer cells than header columns are padded with empty cells.
  void AddRow(std::vector<std::string> cells);
  /// A horizontal rule before the next row (e.g. above a mean row).
  void AddSeparator();
  std::string Format() const;
  /// The same as a Markdown (GFM) pipe table; separators are dropped.
  std::string FormatMarkdown() const;
  /// The header, then every data row (separators dropped): for HTML and CSV renderings.
  std::vector<std::vector<std::string>> Cells() const;

 private:
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;  // an empty row is a separator
};

/// A number with fixed decimals, or "-" for NaN (an undefined figure, e.g. an empty set).
std::string FormatNumber(double v, int decimals = 2);

/// The scores of one estimate as a short report: sample counts, BROAD's total / heading /
/// inclination, and the paper's roll / pitch / yaw, each overall, static and dynamic (deg).
std::string FormatMetricsReport(const OrientationMetrics& m);

/// One labelled result, the unit of the comparison tables.
struct MetricsRow {
  std::string method;
  std::string trial;
  OrientationMetrics metrics;
  double runtime_s = std::numeric_limits<double>::quiet_NaN();
};

/// Rows of a BROAD run: one per trial, then one with trial "mean".
std::vector<MetricsRow> RowsOf(const BroadRunResult& run);

/// Long table: method, trial, total/heading/inclination, roll/pitch/yaw (deg, overall),
/// scored samples, reference gaps, runtime (s).
std::string FormatMetricsTable(const std::vector<MetricsRow>& rows);
/// [{"method":..., "trial":..., "runtime_s":..., <OrientationMetrics::ToJson() keys>}, ...]
nlohmann::json MetricsRowsToJson(const std::vector<MetricsRow>& rows);

/// Comparison of methods over the same trials, the layout of the BROAD README table: one row
/// per trial plus the mean, and for each run the columns total / heading / inclination (deg).
/// Runs must list the same trials in the same order (CHECK).
/// aligned: the aligned scores (runs made with BroadRunOptions::aligned) instead.
std::string FormatBroadComparison(const std::vector<BroadRunResult>& runs, bool aligned = false);
TextTable BroadComparisonTable(const std::vector<BroadRunResult>& runs, bool aligned = false);
/// {"method":..., "trials":[{"trial":..., "runtime_s":..., metrics...}], "mean":{...},
///  "mean_runtime_s":..., "total_runtime_s":...}
nlohmann::json ToJson(const BroadRunResult& run);

}  // namespace mimu::eval

#endif  // MIMU_EVAL_TABLES_H_
