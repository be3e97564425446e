// eval/report.h: the binning and interval helpers on hand-derived cases, the field plot's dip,
// and pages drawn by the real gnuplot: every plot embedded under its id and drawing data, no
// JavaScript, and the refusals (an all-NaN plot, a duplicate id).
#include "eval/report.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "tests/report_check.h"

namespace mimu::eval::report {
namespace {

TEST(ReportBinnedTest, MeanRmsAndPickOverEqualBins) {
  VecX x(6), y(6);
  x << 0, 1, 2, 3, 4, 5;
  y << 1, 3, NAN, 4, -3, 4;
  const Series mean = Binned("m", x, y, 2, Reduce::kMean);
  ASSERT_EQ(mean.x.size(), 2u);
  EXPECT_DOUBLE_EQ(mean.x[0], 1.0);  // centre of samples 0..2
  EXPECT_DOUBLE_EQ(mean.y[0], 2.0);  // (1 + 3) / 2, the NaN ignored
  EXPECT_DOUBLE_EQ(mean.y[1], 5.0 / 3.0);
  const Series rms = Binned("r", x, y, 2, Reduce::kRms);
  EXPECT_DOUBLE_EQ(rms.y[1], std::sqrt((16.0 + 9.0 + 16.0) / 3.0));
  const Series pick = Binned("p", x, y, 2, Reduce::kPick);
  EXPECT_DOUBLE_EQ(pick.x[1], 3.0);
  EXPECT_DOUBLE_EQ(pick.y[1], 4.0);
  // Fewer samples than points: one bin per sample.
  EXPECT_EQ(Binned("a", x, y, 100, Reduce::kMean).y.size(), 6u);
  VecX nan = VecX::Constant(4, NAN);
  EXPECT_TRUE(std::isnan(Binned("n", x.head(4), nan, 2, Reduce::kRms).y[0]));
}

TEST(ReportFlaggedIntervalsTest, MergesCloseStretchesAndKeepsTheLongest) {
  VecX t = VecX::LinSpaced(12, 0.0, 11.0), f(12);
  f << 0, 1, 1, 0, 1, 0, 0, 0, 1, 1, 1, 1;
  // Gaps of 2 s merge with merge_s = 2: [1, 4]; the 3 s gap does not: [8, 11].
  auto iv = FlaggedIntervals(t, f, 2.0, 10);
  ASSERT_EQ(iv.size(), 2u);
  EXPECT_EQ(iv[0], std::make_pair(1.0, 4.0));
  EXPECT_EQ(iv[1], std::make_pair(8.0, 11.0));
  iv = FlaggedIntervals(t, f, 0.5, 2);  // [1,2], [4,4], [8,11]: the two longest, in time order
  ASSERT_EQ(iv.size(), 2u);
  EXPECT_EQ(iv[0], std::make_pair(1.0, 2.0));
  EXPECT_EQ(iv[1], std::make_pair(8.0, 11.0));
}

TEST(ReportFieldPlotTest, DipFromTheAccelerometersUp) {
  // Up = +z (the accelerometer at rest reads +g up); field (0, 20, −40) µT: |m| = √2000 and
  // the field points 63.43° below the horizontal (atan(40 / 20)).
  ImuLog imu;
  imu.t = VecX::LinSpaced(3, 0.0, 0.02);
  imu.gyr = MatX3::Zero(3, 3);
  imu.acc = MatX3::Zero(3, 3);
  imu.acc.col(2).setConstant(9.81);
  imu.mag = MatX3::Zero(3, 3);
  imu.mag.col(1).setConstant(20.0);
  imu.mag.col(2).setConstant(-40.0);
  VecX flag(3);
  flag << 0, 1, 1;
  const Plot p = FieldPlot("f", "field", imu, flag, "rejected", 10);
  ASSERT_EQ(p.series.size(), 2u);
  EXPECT_NEAR(p.series[0].y[0], std::sqrt(2000.0), 1e-12);
  EXPECT_NEAR(p.series[1].y[0], std::atan(2.0) * 180.0 / M_PI, 1e-9);
  EXPECT_TRUE(p.series[1].y2);
  ASSERT_EQ(p.shaded.size(), 1u);
  EXPECT_DOUBLE_EQ(p.shaded[0].first, 0.01);
}

Plot LinesPlot(const std::string& id) {
  Plot p;
  p.id = id;
  p.title = "a \"quoted\" title with 'apostrophes' & <brackets>";
  p.xlabel = "t [s]";
  p.ylabel = "y";
  Series s;
  s.label = "ramp_1";  // underscores stay literal (noenhanced)
  for (int k = 0; k < 50; ++k) {
    s.x.push_back(k);
    s.y.push_back(k == 10 ? NAN : 0.1 * k);
  }
  p.series.push_back(s);
  p.shaded = {{5.0, 9.0}};
  p.shaded_label = "flagged";
  return p;
}

TEST(ReportPageTest, EveryPlotIsEmbeddedAndDrawsData) {
  Plot bars;
  bars.id = "bars";
  bars.kind = Plot::Kind::kBars;
  bars.categories = {"A", "B", "C"};
  Series b1, b2;
  b1.label = "one";
  b1.y = {1.0, 2.0, 3.0};
  b1.err = {0.1, 0.2, 0.3};
  b2.label = "two";
  b2.y = {2.0, NAN, 1.0};
  b2.err = {0.0, 0.0, 0.1};
  bars.series = {b1, b2};
  Plot points;
  points.id = "points";
  points.kind = Plot::Kind::kPoints;
  points.diagonal = true;
  Series p1;
  p1.label = "m";
  p1.x = {1, 2, 3};
  p1.y = {1.1, 1.9, 3.2};
  points.series = {p1};
  Section s1, s2;
  s1.heading = "First <section>";
  s1.plots = {LinesPlot("lines"), bars};
  s2.heading = "Second";
  s2.plots = {points};
  s2.html_after = HtmlTable({{"h1", "h2"}, {"a<b", "1"}});
  const std::string html = ReportHtml("Title & more", "subtitle", {s1, s2});
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_NE(html.find("First &lt;section&gt;"), std::string::npos);
  EXPECT_NE(html.find("<td>a&lt;b</td>"), std::string::npos);
  const std::map<std::string, int> marks = testing::PlotMarks(html);
  ASSERT_EQ(marks.size(), 3u);
  // Lines: 49 finite points in two runs around the NaN; bars: 5 finite values; points: 3.
  EXPECT_GE(marks.at("lines"), 40);
  EXPECT_GE(marks.at("bars"), 5);
  EXPECT_GE(marks.at("points"), 3);
}

TEST(ReportPageTest, RefusesAnEmptyPlotAndDuplicateIds) {
  Plot empty = LinesPlot("empty");
  for (double& y : empty.series[0].y) y = NAN;
  EXPECT_THROW(RenderSvg(empty), Error);
  Section s;
  s.plots = {LinesPlot("same"), LinesPlot("same")};
  EXPECT_THROW(ReportHtml("t", "s", {s}), Error);
}

}  // namespace
}  // namespace mimu::eval::report
