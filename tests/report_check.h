// Checks of an HTML report as a reader would see it (shared by the eval and CLI tests): which
// plots are embedded, and whether each draws data.
#ifndef MIMU_TESTS_REPORT_CHECK_H_
#define MIMU_TESTS_REPORT_CHECK_H_

#include <map>
#include <string>

namespace mimu::testing {

/// Counts `what` in s[begin, end).
inline int CountIn(const std::string& s, const std::string& what, size_t begin, size_t end) {
  int n = 0;
  for (size_t p = s.find(what, begin); p != std::string::npos && p < end;
       p = s.find(what, p + what.size()))
    ++n;
  return n;
}

/// For each inline <svg id="ID"> of a page: the data marks gnuplot drew in its plot groups
/// (gnuplot_plot_K): bars (<polygon), points (#gpPt) and line vertices (" L") beyond the one
/// vertex of each key sample. 0 means an empty picture.
inline std::map<std::string, int> PlotMarks(const std::string& html) {
  std::map<std::string, int> out;
  const std::string open = "<svg id=\"";
  for (size_t p = html.find(open); p != std::string::npos; p = html.find(open, p + 1)) {
    const size_t id0 = p + open.size();
    const std::string id = html.substr(id0, html.find('"', id0) - id0);
    const size_t end = html.find("</svg>", p);
    int marks = 0;
    const std::string group = "<g id=\"gnuplot_plot_";
    for (size_t g = html.find(group, p); g != std::string::npos && g < end;) {
      const size_t next = std::min(html.find(group, g + 1), end);
      const int lines = CountIn(html, " L", g, next);
      marks += CountIn(html, "<polygon", g, next) + CountIn(html, "#gpPt", g, next) +
               (lines > 1 ? lines - 1 : 0);
      g = next < end ? next : std::string::npos;
    }
    out[id] = marks;
  }
  return out;
}

}  // namespace mimu::testing

#endif  // MIMU_TESTS_REPORT_CHECK_H_
