#include "eval/tables.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace mimu::eval {
namespace {

/// Decimals of angles in degrees: 0.01° resolves the sub-degree differences between methods
/// on BROAD (README reference figures are given to 0.01°).
constexpr int kDegDecimals = 2;
constexpr int kRuntimeDecimals = 3;
constexpr char kColumnGap[] = "  ";

nlohmann::json NumberOrNull(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

/// Display width in code points (UTF-8 continuation bytes do not count), so labels with "°"
/// still line up.
size_t DisplayWidth(const std::string& s) {
  size_t chars = 0;
  for (char c : s) chars += (static_cast<unsigned char>(c) & 0xC0) != 0x80;
  return chars;
}

void Pad(std::ostringstream* os, const std::string& s, size_t width, bool left) {
  const size_t chars = DisplayWidth(s);
  const std::string pad(width > chars ? width - chars : 0, ' ');
  *os << (left ? s + pad : pad + s);
}

}  // namespace

TextTable::TextTable(std::vector<std::string> header) : header_(std::move(header)) {
  CHECK(!header_.empty());
}

void TextTable::AddRow(std::vector<std::string> cells) {
  CHECK_LE(cells.size(), header_.size()) << "more cells than columns";
  cells.resize(header_.size());
  if (std::all_of(cells.begin(), cells.end(), [](const std::string& c) { return c.empty(); })) {
    cells[0] = " ";  // keep an all-empty data row distinct from a separator
  }
  rows_.push_back(std::move(cells));
}

void TextTable::AddSeparator() { rows_.emplace_back(); }

std::vector<std::vector<std::string>> TextTable::Cells() const {
  std::vector<std::vector<std::string>> out = {header_};
  for (const auto& row : rows_) {
    if (!row.empty()) out.push_back(row);
  }
  return out;
}

std::string TextTable::FormatMarkdown() const {
  auto line = [](const std::vector<std::string>& cells) {
    std::string s = "|";
    for (const std::string& c : cells) {
      std::string e;
      for (char ch : c) e += ch == '|' ? std::string("\\|") : std::string(1, ch);
      s += " " + e + " |";
    }
    return s + "\n";
  };
  std::string out = line(header_) + "|";
  for (size_t c = 0; c < header_.size(); ++c) out += c == 0 ? " --- |" : " ---: |";
  out += "\n";
  for (const auto& row : rows_) {
    if (!row.empty()) out += line(row);
  }
  return out;
}

std::string TextTable::Format() const {
  std::vector<size_t> width(header_.size());
  for (size_t c = 0; c < header_.size(); ++c) width[c] = DisplayWidth(header_[c]);
  for (const auto& row : rows_) {
    for (size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], DisplayWidth(row[c]));
  }
  size_t total = 0;
  for (size_t c = 0; c < width.size(); ++c) total += width[c] + (c ? 2 : 0);
  std::ostringstream os;
  const auto emit = [&](const std::vector<std::string>& row) {
    for (size_t c = 0; c < row.size(); ++c) {
      if (c) os << kColumnGap;
      Pad(&os, row[c], width[c], c == 0);
    }
    os << "\n";
  };
  emit(header_);
  os << std::string(total, '-') << "\n";
  for (const auto& row : rows_) {
    if (row.empty()) {
      os << std::string(total, '-') << "\n";
    } else {
      emit(row);
    }
  }
  return os.str();
}

std::string FormatNumber(double v, int decimals) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

std::string FormatMetricsReport(const OrientationMetrics& m) {
  std::ostringstream os;
  os << "scored samples: " << m.all.samples << " (" << m.samples_in_mask << " in mask, "
     << m.reference_nan_skipped << " without reference, " << m.estimate_nan_skipped
     << " without estimate); static " << m.static_.samples << ", dynamic " << m.dynamic.samples
     << "\n";
  if (m.time_offset_removed) {
    os << "time offset removed: the IMU lags the reference by "
       << FormatNumber(1e3 * m.time_offset_s, 3) << " ms\n";
  }
  if (m.constant_rotations_removed) {
    os << "constant rotations removed: earth frame [" << FormatNumber(m.earth_rotation_deg.x(), 3)
       << " " << FormatNumber(m.earth_rotation_deg.y(), 3) << " "
       << FormatNumber(m.earth_rotation_deg.z(), 3) << "] deg, sensor frame ["
       << FormatNumber(m.sensor_rotation_deg.x(), 3) << " "
       << FormatNumber(m.sensor_rotation_deg.y(), 3) << " "
       << FormatNumber(m.sensor_rotation_deg.z(), 3) << "] deg\n";
  }
  if (m.heading_offset_removed) {
    os << "heading offset removed: " << FormatNumber(m.heading_offset_deg, 3) << " deg\n";
  }
  TextTable t({"RMSE (deg)", "total", "heading", "inclination", "roll", "pitch", "yaw"});
  const auto row = [&](const char* label, const RmseSet& s) {
    t.AddRow({label, FormatNumber(s.total_deg, kDegDecimals),
              FormatNumber(s.heading_deg, kDegDecimals),
              FormatNumber(s.inclination_deg, kDegDecimals), FormatNumber(s.roll_deg, kDegDecimals),
              FormatNumber(s.pitch_deg, kDegDecimals), FormatNumber(s.yaw_deg, kDegDecimals)});
  };
  row("all", m.all);
  row("static", m.static_);
  row("dynamic", m.dynamic);
  os << t.Format();
  return os.str();
}

std::vector<MetricsRow> RowsOf(const BroadRunResult& run) {
  std::vector<MetricsRow> rows;
  for (const auto& t : run.trials) rows.push_back({run.method, t.name, t.metrics, t.runtime_s});
  rows.push_back({run.method, "mean", run.mean, run.mean_runtime_s});
  return rows;
}

std::string FormatMetricsTable(const std::vector<MetricsRow>& rows) {
  TextTable t({"method", "trial", "total", "heading", "incl.", "roll", "pitch", "yaw", "samples",
               "ref. gaps", "runtime s"});
  for (const auto& r : rows) {
    const RmseSet& s = r.metrics.all;
    t.AddRow({r.method, r.trial, FormatNumber(s.total_deg, kDegDecimals),
              FormatNumber(s.heading_deg, kDegDecimals),
              FormatNumber(s.inclination_deg, kDegDecimals), FormatNumber(s.roll_deg, kDegDecimals),
              FormatNumber(s.pitch_deg, kDegDecimals), FormatNumber(s.yaw_deg, kDegDecimals),
              std::to_string(s.samples), std::to_string(r.metrics.reference_nan_skipped),
              FormatNumber(r.runtime_s, kRuntimeDecimals)});
  }
  return t.Format();
}

nlohmann::json MetricsRowsToJson(const std::vector<MetricsRow>& rows) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& r : rows) {
    nlohmann::json j = r.metrics.ToJson();
    j["method"] = r.method;
    j["trial"] = r.trial;
    j["runtime_s"] = NumberOrNull(r.runtime_s);
    out.push_back(std::move(j));
  }
  return out;
}

std::string FormatBroadComparison(const std::vector<BroadRunResult>& runs, bool aligned) {
  return BroadComparisonTable(runs, aligned).Format();
}

TextTable BroadComparisonTable(const std::vector<BroadRunResult>& runs, bool aligned) {
  CHECK(!runs.empty());
  std::vector<std::string> header = {"trial"};
  for (const auto& run : runs) {
    header.push_back(run.method + " total");
    header.push_back("heading");
    header.push_back("incl.");
  }
  TextTable t(header);
  const size_t n = runs[0].trials.size();
  for (size_t i = 0; i < n; ++i) {
    std::vector<std::string> row = {runs[0].trials[i].name};
    for (const auto& run : runs) {
      CHECK_EQ(run.trials.size(), n) << "runs over different trial sets";
      CHECK_EQ(run.trials[i].name, runs[0].trials[i].name) << "runs in different order";
      CHECK(!aligned || run.trials[i].aligned) << "no aligned scores";
      const RmseSet& s = aligned ? run.trials[i].aligned->all : run.trials[i].metrics.all;
      row.push_back(FormatNumber(s.total_deg, kDegDecimals));
      row.push_back(FormatNumber(s.heading_deg, kDegDecimals));
      row.push_back(FormatNumber(s.inclination_deg, kDegDecimals));
    }
    t.AddRow(row);
  }
  t.AddSeparator();
  std::vector<std::string> mean = {"mean"};
  for (const auto& run : runs) {
    const RmseSet& s = aligned ? run.aligned_mean->all : run.mean.all;
    mean.push_back(FormatNumber(s.total_deg, kDegDecimals));
    mean.push_back(FormatNumber(s.heading_deg, kDegDecimals));
    mean.push_back(FormatNumber(s.inclination_deg, kDegDecimals));
  }
  t.AddRow(mean);
  return t;
}

nlohmann::json ToJson(const BroadRunResult& run) {
  nlohmann::json trials = nlohmann::json::array();
  for (const auto& t : run.trials) {
    nlohmann::json j = t.metrics.ToJson();
    if (t.aligned) j["aligned"] = t.aligned->ToJson();
    j["trial"] = t.name;
    j["runtime_s"] = t.runtime_s;
    j["imu_samples"] = t.samples;
    trials.push_back(std::move(j));
  }
  return {{"method", run.method},
          {"trials", trials},
          {"mean", run.mean.ToJson()},
          {"aligned_mean", run.aligned_mean ? run.aligned_mean->ToJson() : nlohmann::json()},
          {"mean_runtime_s", run.mean_runtime_s},
          {"total_runtime_s", run.total_runtime_s}};
}

}  // namespace mimu::eval
