#include "eval/report.h"

#include <glog/logging.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include "core/conventions.h"
#include "core/error.h"
#include "core/io/csv.h"

namespace mimu::eval::report {
namespace {

namespace fs = std::filesystem;

/// A temporary directory removed when the object goes (the plot's data, script and SVG).
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "mimu_plot_XXXXXX").string();
    if (mkdtemp(tmpl.data()) == nullptr) throw Error("report: cannot create a temporary directory");
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

/// A gnuplot string literal (single quotes; a quote is doubled).
std::string Quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'')
      out += "''";
    else if (c != '\n')
      out += c;
  }
  return out + "'";
}

std::string Num(double v) {
  if (!std::isfinite(v)) return "NaN";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.9g", v);
  return buf;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A palette that stays apart in print and for common colour-vision deficiencies (Okabe & Ito).
const char* const kColours[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7",
                                "#E69F00", "#56B4E9", "#000000", "#F0E442"};
std::string Colour(size_t i) { return kColours[i % (sizeof(kColours) / sizeof(kColours[0]))]; }

/// The gnuplot script and data file of a plot.
void WritePlotFiles(const Plot& p, const std::string& data, const std::string& svg,
                    std::string* script) {
  std::ostringstream d, s;
  s << "set terminal svg size " << p.width << "," << p.height
    << " noenhanced font 'DejaVu Sans,11' background '#ffffff'\n"
    << "set output " << Quoted(svg) << "\n"
    << "set datafile missing 'NaN'\n"
    << "set title " << Quoted(p.title) << "\n"
    << "set xlabel " << Quoted(p.xlabel) << "\n"
    << "set ylabel " << Quoted(p.ylabel) << "\n"
    << "set grid lc rgb '#dddddd'\n"
    << "set key outside right top box opaque\n";
  if (p.kind == Plot::Kind::kBars) {
    const bool errors = std::any_of(p.series.begin(), p.series.end(),
                                    [](const Series& x) { return !x.err.empty(); });
    s << "set style data histogram\n"
      << (errors ? "set style histogram errorbars gap 1 lw 1\n"
                 : "set style histogram clustered gap 1\n")
      << "set style fill solid 0.85 border -1\n"
      << "set boxwidth 0.9\n"
      << "set yrange [0:*]\n"
      << "set xtics rotate by -35 scale 0\n";
    // Room for the rotated labels: their height, in character heights, is about a third of
    // their length (sin 35° times the width-to-height ratio of a character).
    size_t longest = 1;
    for (const std::string& c : p.categories) longest = std::max(longest, c.size());
    s << "set bmargin " << 3 + static_cast<int>(0.33 * static_cast<double>(longest)) << "\n";
    for (size_t c = 0; c < p.categories.size(); ++c) {
      d << '"' << p.categories[c] << '"';
      for (const Series& x : p.series) {
        d << ' ' << Num(c < x.y.size() ? x.y[c] : NAN);
        if (errors) d << ' ' << Num(c < x.err.size() ? x.err[c] : 0.0);
      }
      d << '\n';
    }
    s << "plot ";
    for (size_t i = 0; i < p.series.size(); ++i) {
      const size_t col = errors ? 2 + 2 * i : 2 + i;
      s << (i ? ", " : "") << Quoted(data) << " using " << col;
      if (errors) s << ":" << col + 1;
      s << (i == 0 ? ":xtic(1)" : "") << " title " << Quoted(p.series[i].label) << " lc rgb '"
        << (p.series[i].colour.empty() ? Colour(i) : p.series[i].colour) << "'";
    }
    s << "\n";
  } else {
    const bool any_y2 =
        std::any_of(p.series.begin(), p.series.end(), [](const Series& x) { return x.y2; });
    if (any_y2) s << "set y2label " << Quoted(p.y2label) << "\nset y2tics\nset ytics nomirror\n";
    int obj = 1;
    for (const auto& [a, b] : p.shaded) {
      s << "set object " << obj++ << " rect from " << Num(a) << ", graph 0 to " << Num(b)
        << ", graph 1 behind fc rgb '#f6c6c0' fs solid 0.6 noborder\n";
    }
    for (size_t i = 0; i < p.series.size(); ++i) {
      const Series& x = p.series[i];
      d << "# " << x.label << "\n";
      for (size_t k = 0; k < x.x.size() && k < x.y.size(); ++k) {
        d << Num(x.x[k]) << ' ' << Num(x.y[k]) << '\n';
      }
      d << "\n\n";
    }
    s << "plot ";
    size_t i = 0;
    for (; i < p.series.size(); ++i) {
      const Series& x = p.series[i];
      s << (i ? ", " : "") << Quoted(data) << " index " << i << " using 1:2"
        << (x.y2 ? " axes x1y2" : "")
        << (p.kind == Plot::Kind::kPoints ? " with points pt 7 ps 0.8" : " with lines lw 1.3")
        << " lc rgb '" << (x.colour.empty() ? Colour(i) : x.colour) << "' title "
        << Quoted(x.label);
    }
    if (p.kind == Plot::Kind::kPoints && p.diagonal) {
      s << ", x with lines dt 2 lc rgb '#888888' title 'y = x'";
    }
    if (!p.shaded.empty() && !p.shaded_label.empty()) {
      // A key entry for the shading (the rectangles themselves have none).
      s << ", NaN with boxes fs solid 0.6 lc rgb '#f6c6c0' title " << Quoted(p.shaded_label);
    }
    s << "\n";
  }
  std::ofstream(data) << d.str();
  *script = s.str();
}

}  // namespace

int Plot::FinitePoints() const {
  int n = 0;
  for (const Series& s : series) {
    for (double v : s.y) n += std::isfinite(v) ? 1 : 0;
  }
  return n;
}

std::string RenderSvg(const Plot& plot) {
  if (plot.FinitePoints() == 0) throw Error("report: plot '" + plot.id + "' has no finite point");
  TempDir dir;
  const std::string data = dir.path() + "/data.txt", svg = dir.path() + "/plot.svg",
                    script_path = dir.path() + "/plot.gp", err = dir.path() + "/stderr.txt";
  std::string script;
  WritePlotFiles(plot, data, svg, &script);
  std::ofstream(script_path) << script;
  const std::string cmd = "gnuplot " + script_path + " > /dev/null 2> " + err;
  const int rc = std::system(cmd.c_str());
  std::string out = ReadAll(svg);
  if (rc != 0 || out.find("<svg") == std::string::npos) {
    std::string msg = ReadAll(err);
    if (msg.size() > 400) msg = msg.substr(0, 400) + "...";
    throw Error("report: gnuplot failed on plot '" + plot.id +
                "' (is gnuplot installed? scripts/install_deps.sh installs gnuplot-nox)" +
                (msg.empty() ? std::string() : ": " + msg));
  }
  // Inline: drop everything before <svg and give it the plot's id.
  out = out.substr(out.find("<svg"));
  out.insert(4, " id=\"" + Escape(plot.id) + "\" class=\"plot\"");
  return out;
}

std::string Escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string HtmlTable(const std::vector<std::vector<std::string>>& rows) {
  if (rows.empty()) return "";
  std::ostringstream h;
  h << "<div class=\"table\"><table>\n<thead><tr>";
  for (const std::string& c : rows[0]) h << "<th>" << Escape(c) << "</th>";
  h << "</tr></thead>\n<tbody>\n";
  for (size_t r = 1; r < rows.size(); ++r) {
    h << "<tr>";
    for (const std::string& c : rows[r]) h << "<td>" << Escape(c) << "</td>";
    h << "</tr>\n";
  }
  h << "</tbody></table></div>\n";
  return h.str();
}

std::string ReportHtml(const std::string& title, const std::string& subtitle,
                       const std::vector<Section>& sections) {
  std::set<std::string> ids;
  for (const Section& s : sections) {
    for (const Plot& p : s.plots) {
      if (!ids.insert(p.id).second) throw Error("report: plot id '" + p.id + "' used twice");
    }
  }
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>"
    << Escape(title) << "</title>\n<style>\n"
    << "body{font-family:'DejaVu Sans',sans-serif;max-width:1200px;margin:1.5em auto;"
       "padding:0 1em;color:#222}\n"
    << "h1{font-size:1.6em}h2{font-size:1.25em;border-bottom:1px solid #ccc;margin-top:2em}\n"
    << "table{border-collapse:collapse;font-size:0.85em;margin:0.8em 0}\n"
    << "th,td{border:1px solid #ccc;padding:2px 6px;text-align:right}\n"
    << "th:first-child,td:first-child{text-align:left}\n"
    << "th{background:#f0f0f0}\nsvg.plot{display:block;max-width:100%;height:auto;margin:0.6em 0}\n"
    << "nav a{margin-right:1em}\n.note{color:#555;font-size:0.9em}\n"
    << "div.table{overflow-x:auto}\n"
    << "</style>\n</head>\n<body>\n<h1>" << Escape(title) << "</h1>\n<p class=\"note\">"
    << Escape(subtitle) << "</p>\n<nav>";
  for (size_t i = 0; i < sections.size(); ++i) {
    h << "<a href=\"#s" << i << "\">" << Escape(sections[i].heading) << "</a>";
  }
  h << "</nav>\n";
  for (size_t i = 0; i < sections.size(); ++i) {
    const Section& s = sections[i];
    h << "<h2 id=\"s" << i << "\">" << Escape(s.heading) << "</h2>\n" << s.html << "\n";
    for (const Plot& p : s.plots) h << RenderSvg(p) << "\n";
    h << s.html_after << "\n";
  }
  h << "</body>\n</html>\n";
  return h.str();
}

void WriteReport(const std::string& path, const std::string& title, const std::string& subtitle,
                 const std::vector<Section>& sections) {
  io::WriteFileAtomic(path, ReportHtml(title, subtitle, sections));
}

Series Binned(const std::string& label, const VecX& x, const VecX& y, int max_points,
              Reduce reduce) {
  const bool rms = reduce == Reduce::kRms;
  CHECK(x.size() == y.size()) << "Binned: sizes differ";
  CHECK(max_points >= 2) << "Binned: max_points < 2";
  Series s;
  s.label = label;
  const int n = static_cast<int>(x.size());
  const int bins = std::min(n, max_points);
  for (int b = 0; b < bins; ++b) {
    const int k0 = static_cast<int>(static_cast<long long>(b) * n / bins);
    const int k1 = static_cast<int>(static_cast<long long>(b + 1) * n / bins);
    if (reduce == Reduce::kPick) {
      s.x.push_back(x[k0]);
      s.y.push_back(y[k0]);
      continue;
    }
    double sum = 0.0;
    int count = 0;
    for (int k = k0; k < k1; ++k) {
      if (!std::isfinite(y[k])) continue;
      sum += rms ? y[k] * y[k] : y[k];
      ++count;
    }
    s.x.push_back(0.5 * (x[k0] + x[k1 - 1]));
    s.y.push_back(count == 0 ? NAN : rms ? std::sqrt(sum / count) : sum / count);
  }
  return s;
}

std::vector<std::pair<double, double>> FlaggedIntervals(const VecX& t, const VecX& flag,
                                                        double merge_s, int max_intervals) {
  std::vector<std::pair<double, double>> out;
  for (int k = 0; k < flag.size(); ++k) {
    if (!(flag[k] >= 0.5)) continue;
    const bool continues = k > 0 && flag[k - 1] >= 0.5;
    if (!out.empty() && (continues || t[k] - out.back().second <= merge_s)) {
      out.back().second = t[k];
    } else {
      out.emplace_back(t[k], t[k]);
    }
  }
  if (static_cast<int>(out.size()) > max_intervals) {
    std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
      return a.second - a.first > b.second - b.first;
    });
    out.resize(max_intervals);
    std::sort(out.begin(), out.end());
  }
  return out;
}

Plot FieldPlot(const std::string& id, const std::string& title, const ImuLog& imu,
               const VecX& flagged, const std::string& shaded_label, int max_points) {
  const int n = imu.size();
  VecX mag(n), dip(n);
  for (int k = 0; k < n; ++k) {
    const Vec3 m = imu.mag.row(k), a = imu.acc.row(k);
    mag[k] = m.norm();
    // The accelerometer at rest reads +g along up (core/conventions.h): the dip is the angle of
    // the field below the horizontal, asin(−m·up / |m|).
    const double c = -m.dot(a) / (m.norm() * a.norm());
    dip[k] = (m.norm() > 0 && a.norm() > 0) ? std::asin(std::clamp(c, -1.0, 1.0)) * kRadToDeg : NAN;
  }
  Plot p;
  p.id = id;
  p.title = title;
  p.xlabel = "time [s]";
  p.ylabel = "field magnitude [uT]";
  p.y2label = "dip [deg]";
  p.series.push_back(Binned("|m|", imu.t, mag, max_points, Reduce::kMean));
  Series d = Binned("dip", imu.t, dip, max_points, Reduce::kMean);
  d.y2 = true;
  p.series.push_back(std::move(d));
  if (flagged.size() == n) {
    const double span = n > 1 ? imu.t[n - 1] - imu.t[0] : 0.0;
    p.shaded = FlaggedIntervals(imu.t, flagged, span / 500.0, 300);
    p.shaded_label = shaded_label;
  }
  return p;
}

}  // namespace mimu::eval::report
