// Magnetic disturbance detection (smoother/disturbance.h) on hand-built per-knot series. Knots
// every 1/8 s, a binary fraction, so that durations and margins compare exactly.
#include "smoother/disturbance.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/conventions.h"
#include "smoother/state.h"

namespace mimu::smoother {
namespace {

constexpr double kDt = 0.125;  // s per knot
constexpr int kN = 160;        // 20 s
constexpr double kNormRef = 50.0;
constexpr double kDipRef = 1.0;  // rad
constexpr double kHeadingRef = 0.3;

std::vector<double> Times(int n = kN) {
  std::vector<double> t(n);
  for (int i = 0; i < n; ++i) t[i] = i * kDt;
  return t;
}

/// Norms whose score |F/F_ref − 1| / threshold equals `score[i]` (threshold 0.05).
std::vector<double> NormsForScores(const std::vector<double>& score) {
  std::vector<double> n(score.size());
  for (size_t i = 0; i < score.size(); ++i) n[i] = kNormRef * (1.0 + 0.05 * score[i]);
  return n;
}

/// Parameters with widening and gap filling off, so each rule is seen alone.
DisturbanceParams Plain() {
  DisturbanceParams p;
  p.norm_threshold_rel = 0.05;
  p.dip_threshold_deg = 0.1 * kRadToDeg;
  p.heading_threshold_deg = 0.1 * kRadToDeg;
  p.hysteresis = 0.6;
  p.min_clean_s = 0.0;
  p.margin_s = 0.0;
  return p;
}

std::vector<bool> Detect(const std::vector<double>& score, const DisturbanceParams& p) {
  return DetectMagDisturbance(Times(static_cast<int>(score.size())), NormsForScores(score), {}, {},
                              {}, kNormRef, kDipRef, kHeadingRef, p);
}

/// Indices of flagged knots as a compact string "[a, b)" list, for readable failures.
std::string Runs(const std::vector<bool>& f) {
  std::string s;
  for (size_t i = 0; i < f.size(); ++i) {
    if (f[i] && (i == 0 || !f[i - 1])) s += "[" + std::to_string(i) + ", ";
    if (f[i] && (i + 1 == f.size() || !f[i + 1])) s += std::to_string(i + 1) + ") ";
  }
  return s.empty() ? "none" : s;
}

std::vector<bool> Range(int n, int begin, int end) {
  std::vector<bool> f(n, false);
  for (int i = begin; i < end; ++i) f[i] = true;
  return f;
}

TEST(SmootherDisturbanceTest, CleanSeriesIsNotFlagged) {
  const std::vector<double> score(kN, 0.9);  // just below the threshold everywhere
  EXPECT_EQ(Runs(Detect(score, Plain())), "none");
}

TEST(SmootherDisturbanceTest, StepAboveThresholdIsFlagged) {
  std::vector<double> score(kN, 0.0);
  for (int i = 40; i < 60; ++i) score[i] = 1.5;  // 7.5 % above the reference
  EXPECT_EQ(Runs(Detect(score, Plain())), Runs(Range(kN, 40, 60)));
  // Below the reference counts the same (|F/F_ref − 1|).
  std::vector<double> norm(kN, kNormRef);
  for (int i = 40; i < 60; ++i) norm[i] = kNormRef * (1.0 - 0.075);
  EXPECT_EQ(Runs(DetectMagDisturbance(Times(), norm, {}, {}, {}, kNormRef, kDipRef, kHeadingRef,
                                      Plain())),
            Runs(Range(kN, 40, 60)));
}

TEST(SmootherDisturbanceTest, HysteresisHoldsUntilBelowTheFraction) {
  // 1.5 at knots 40–49, then 0.8 (below the threshold, above the 0.6 hysteresis fraction) at
  // 50–69, then 0.5 (below it) from 70: the disturbance lasts through 69.
  std::vector<double> score(kN, 0.0);
  for (int i = 40; i < 50; ++i) score[i] = 1.5;
  for (int i = 50; i < 70; ++i) score[i] = 0.8;
  for (int i = 70; i < 90; ++i) score[i] = 0.5;
  EXPECT_EQ(Runs(Detect(score, Plain())), Runs(Range(kN, 40, 70)));
  // The same plateau of 0.8 with no crossing of 1 is not a disturbance.
  std::vector<double> plateau(kN, 0.0);
  for (int i = 50; i < 70; ++i) plateau[i] = 0.8;
  EXPECT_EQ(Runs(Detect(plateau, Plain())), "none");
  // A lower hysteresis fraction (0.4) keeps the 0.5 stretch too.
  DisturbanceParams low = Plain();
  low.hysteresis = 0.4;
  EXPECT_EQ(Runs(Detect(score, low)), Runs(Range(kN, 40, 90)));
}

TEST(SmootherDisturbanceTest, HysteresisAppliesOnTheRisingEdgeToo) {
  // The detector runs the state machine backwards as well (disturbance.cc): the approach of a
  // source, above the hysteresis fraction before the threshold crossing, is flagged like the
  // retreat after it.
  std::vector<double> score(kN, 0.0);
  for (int i = 30; i < 40; ++i) score[i] = 0.8;  // approach
  for (int i = 40; i < 50; ++i) score[i] = 1.5;
  for (int i = 50; i < 60; ++i) score[i] = 0.8;  // retreat
  EXPECT_EQ(Runs(Detect(score, Plain())), Runs(Range(kN, 30, 60)));
}

TEST(SmootherDisturbanceTest, ShortCleanGapsAreFilledLongOnesAreNot) {
  DisturbanceParams p = Plain();
  p.min_clean_s = 1.0;
  std::vector<double> score(kN, 0.0);
  for (int i = 20; i < 30; ++i) score[i] = 2.0;
  // gap 30–33: 4 knots spanning 0.375 s < 1 s → filled
  for (int i = 34; i < 44; ++i) score[i] = 2.0;
  // gap 44–67: 24 knots spanning 2.875 s → kept clean
  for (int i = 68; i < 78; ++i) score[i] = 2.0;
  EXPECT_EQ(Runs(Detect(score, p)), "[20, 44) [68, 78) ");
  // Clean stretches at the start and end are not gaps "between disturbances": even with a
  // minimum longer than the log they stay clean.
  p.min_clean_s = 100.0;
  EXPECT_EQ(Runs(Detect(score, p)), "[20, 78) ");
}

TEST(SmootherDisturbanceTest, MarginWidensBothSides) {
  DisturbanceParams p = Plain();
  p.margin_s = 0.5;  // 4 knots of 0.125 s
  std::vector<double> score(kN, 0.0);
  score[80] = 3.0;
  for (int i = 100; i < 110; ++i) score[i] = 3.0;
  EXPECT_EQ(Runs(Detect(score, p)), "[76, 85) [96, 114) ");
  // At the ends of the log the margin is clipped.
  std::vector<double> edge(kN, 0.0);
  edge[1] = 3.0;
  edge[kN - 1] = 3.0;
  EXPECT_EQ(Runs(Detect(edge, p)), Runs(Range(kN, 0, 6)) + "[155, 160) ");
}

TEST(SmootherDisturbanceTest, DipDeviationIsTestedWhenGiven) {
  const std::vector<double> norm(kN, kNormRef);
  std::vector<double> dip(kN, kDipRef);
  for (int i = 50; i < 60; ++i) dip[i] = kDipRef - 0.15;  // 1.5 × the 0.1 rad threshold
  EXPECT_EQ(Runs(DetectMagDisturbance(Times(), norm, dip, {}, {}, kNormRef, kDipRef, kHeadingRef,
                                      Plain())),
            Runs(Range(kN, 50, 60)));
  // Without the dip series only the (clean) magnitude is tested.
  EXPECT_EQ(Runs(DetectMagDisturbance(Times(), norm, {}, {}, {}, kNormRef, kDipRef, kHeadingRef,
                                      Plain())),
            "none");
}

TEST(SmootherDisturbanceTest, HeadingIsTestedOnlyWhereChecked) {
  const std::vector<double> norm(kN, kNormRef);
  std::vector<double> heading(kN, kHeadingRef);
  for (int i = 20; i < 40; ++i) heading[i] = kHeadingRef + 0.2;  // 2 × the threshold
  for (int i = 80; i < 100; ++i) heading[i] = kHeadingRef - 0.2;
  std::vector<bool> checked(kN, true);
  for (int i = 70; i < 110; ++i) checked[i] = false;  // e.g. fast motion
  const DisturbanceParams p = Plain();
  EXPECT_EQ(Runs(DetectMagDisturbance(Times(), norm, {}, heading, checked, kNormRef, kDipRef,
                                      kHeadingRef, p)),
            Runs(Range(kN, 20, 40)));
  // An empty mask checks every knot.
  EXPECT_EQ(
      Runs(DetectMagDisturbance(Times(), norm, {}, heading, {}, kNormRef, kDipRef, kHeadingRef, p)),
      "[20, 40) [80, 100) ");
}

TEST(SmootherDisturbanceTest, HeadingDeviationWrapsAroundPi) {
  // Reference 3.1 rad, reading −3.13 rad: 2π − 6.23 ≈ 0.053 rad apart, below the 0.1 threshold
  // (unwrapped it would be 6.23 rad). −3.0 rad is 0.183 rad apart: above.
  const int n = 40;
  const std::vector<double> norm(n, kNormRef);
  std::vector<double> heading(n, 3.1);
  for (int i = 10; i < 20; ++i) heading[i] = -3.13;
  for (int i = 30; i < 35; ++i) heading[i] = -3.0;
  EXPECT_EQ(
      Runs(DetectMagDisturbance(Times(n), norm, {}, heading, {}, kNormRef, kDipRef, 3.1, Plain())),
      Runs(Range(n, 30, 35)));
}

TEST(SmootherDisturbanceTest, ScoreIsTheLargestRelativeDeviation) {
  // Each deviation alone at 0.7 of its threshold sets the score to 0.7, not their sum (2.1):
  // no crossing of 1, nothing flagged.
  std::vector<double> norm(kN, kNormRef * (1.0 + 0.05 * 0.7));
  std::vector<double> dip(kN, kDipRef + 0.1 * 0.7);
  std::vector<double> heading(kN, kHeadingRef + 0.1 * 0.7);
  EXPECT_EQ(Runs(DetectMagDisturbance(Times(), norm, dip, heading, {}, kNormRef, kDipRef,
                                      kHeadingRef, Plain())),
            "none");
}

// --- Segment compensation (internal::CompensateSegments) on exact knot means. ---

/// Knots every 0.04 s with orientations of a smooth 3-axis rotation, knot-mean readings of
/// the field h_E (plus `offset_S` in the sensor frame on knots [a, b) and `offset_E` in the
/// earth frame on [c, d)), and no rotation within a knot (mag_rot_mean = I).
struct SegmentCase {
  std::vector<KnotInterval> iv;
  std::vector<double> t;
  internal::State st;
  Vec3 h_E = Vec3(0.0, 20.0, -45.0);
};

SegmentCase MakeSegmentCase(int n, int a, int b, const Vec3& offset_S, int c, int d,
                            const Vec3& offset_E) {
  SegmentCase sc;
  sc.iv.resize(n);
  sc.st.q.resize(4 * (n + 1));
  sc.st.knot_seg.assign(n, -1);
  for (int i = 0; i <= n; ++i) {
    const double t = 0.04 * i;
    sc.st.SetQ(i, QuatExp(Vec3(0.9 * std::sin(0.8 * t), 0.7 * std::sin(1.3 * t + 1.0),
                               2.0 * std::sin(0.35 * t + 2.0))));
  }
  for (int i = 0; i < n; ++i) {
    sc.t.push_back(0.04 * i);
    Vec3 m = sc.st.Q(i).conjugate() * sc.h_E;
    if (i >= a && i < b) m += offset_S;
    if (i >= c && i < d) m += sc.st.Q(i).conjugate() * offset_E;
    sc.iv[i].mag_mean = m;
    sc.iv[i].mag_rot_mean = Mat3::Identity();
  }
  return sc;
}

SegmentHardIronParams SegmentParams() {
  SegmentHardIronParams p;
  p.min_s = 5.0;
  p.fit_rel = 0.08;
  return p;
}

TEST(SmootherSegmentTest, AttachedMagnetIsFittedAndItsKnotsReadmitted) {
  // A magnet attached over knots [100, 600) (20 s), 40 % of |h_E|; the detector's run also
  // covers 200 clean knots after it (8 s: margins and heading-test failures), which a plain
  // least-squares fit over the whole run would let pull the offset towards zero.
  const Vec3 b(8.0, -12.0, 15.0);
  SegmentCase sc = MakeSegmentCase(1000, 100, 600, b, 0, 0, Vec3::Zero());
  std::vector<bool> bad = Range(1000, 100, 800);
  internal::CompensateSegments(sc.iv, sc.t, sc.h_E, SegmentParams(), /*verbose=*/false, &bad,
                               &sc.st);
  ASSERT_EQ(sc.st.seg_hi.size(), 3u);
  EXPECT_NEAR((Vec3(sc.st.seg_hi[0], sc.st.seg_hi[1], sc.st.seg_hi[2]) - b).norm(), 0.0, 1e-9);
  EXPECT_EQ(Runs(bad), "[600, 800) ");  // the clean tail stays rejected (no offset there)
  for (int i = 0; i < 1000; ++i) EXPECT_EQ(sc.st.knot_seg[i], i >= 100 && i < 600 ? 0 : -1) << i;
}

TEST(SmootherSegmentTest, EarthFixedDisturbanceIsNotCompensated) {
  // A stationary magnet: a constant earth-frame field, a rotating offset in the sensor frame.
  SegmentCase sc = MakeSegmentCase(1000, 0, 0, Vec3::Zero(), 100, 600, Vec3(10.0, -15.0, 12.0));
  std::vector<bool> bad = Range(1000, 100, 600);
  internal::CompensateSegments(sc.iv, sc.t, sc.h_E, SegmentParams(), /*verbose=*/false, &bad,
                               &sc.st);
  EXPECT_TRUE(sc.st.seg_hi.empty());
  EXPECT_EQ(Runs(bad), "[100, 600) ");
}

TEST(SmootherSegmentTest, ShortRunsAreLeftAlone) {
  SegmentCase sc = MakeSegmentCase(400, 100, 200, Vec3(8.0, -12.0, 15.0), 0, 0, Vec3::Zero());
  std::vector<bool> bad = Range(400, 100, 200);  // 4 s < min_s
  internal::CompensateSegments(sc.iv, sc.t, sc.h_E, SegmentParams(), /*verbose=*/false, &bad,
                               &sc.st);
  EXPECT_TRUE(sc.st.seg_hi.empty());
  EXPECT_EQ(Runs(bad), "[100, 200) ");
}

}  // namespace
}  // namespace mimu::smoother
