// Marker clusters to orientation (calib/marker_cluster.h): exact hand-made clusters with a
// hand-derived marker frame, the simulator's noisy cluster with dropouts against its true pose,
// gap rules (too few, collinear, ghost and swapped markers), errors and params.
#include "calib/marker_cluster.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/conventions.h"
#include "core/params_json.h"
#include "sim/scenarios.h"
#include "tests/core/expect_error.h"
#include "tests/params_check.h"

namespace mimu::calib {
namespace {

using testing::ExpectErrorContains;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A 4-marker cluster in a body frame B. Marker 1 lies along +y_B from marker 0 and marker 2 to
// its −x_B side, so the Gram–Schmidt frame (x along m1 − m0, z along x × (m2 − m0)) is
// x = +y_B, z = (0,1,0) × (−0.08,0.03,0)/|..| = +z_B, y = z × x = −x_B: the marker frame is B
// turned by +90° about z_B, R_B_marker = Rz(90°), with origin at marker 0.
std::vector<Vec3> BodyCluster() {
  const Vec3 m0(0.01, 0.02, 0.0);
  return {m0, m0 + Vec3(0.0, 0.1, 0.0), m0 + Vec3(-0.08, 0.03, 0.0), m0 + Vec3(0.02, 0.05, 0.03)};
}
// The same markers in that frame, marker_i = Rz(90°)ᵀ (b_i − b_0): (x, y) -> (y, −x).
std::vector<Vec3> ClusterInMarkerFrame() {
  return {Vec3(0.0, 0.0, 0.0), Vec3(0.1, 0.0, 0.0), Vec3(0.03, 0.08, 0.0), Vec3(0.05, -0.02, 0.03)};
}
const Quat kBodyMarker(Eigen::AngleAxisd(kPi / 2, Vec3::UnitZ()));

// Frame k's pose of B in the mocap world: rotations from 0 up to π (about changing axes) and
// positions a metre or two from the origin.
Quat BodyRotation(int k, int n) {
  const double angle = kPi * k / (n - 1);
  const Vec3 axis =
      Vec3(std::cos(0.7 * k), std::sin(0.7 * k), 0.5 * std::cos(1.3 * k)).normalized();
  return Quat(Eigen::AngleAxisd(angle, axis));
}
Vec3 BodyPosition(int k) {
  return Vec3(1.0 + 0.1 * std::sin(0.3 * k), -2.0 + 0.05 * k, 0.8 + 0.01 * std::cos(k));
}

/// Exact markers x_i = R_k b_i + p_k of the body cluster in n frames.
MocapLog ExactLog(int n, const std::vector<Vec3>& body = BodyCluster()) {
  MocapLog log;
  const int nm = static_cast<int>(body.size());
  log.t.resize(n);
  log.markers.resize(n, 3 * nm);
  for (int k = 0; k < n; ++k) {
    log.t[k] = k / 120.0;
    const Quat q = BodyRotation(k, n);
    for (int i = 0; i < nm; ++i) {
      log.markers.block<1, 3>(k, 3 * i) = (q * body[i] + BodyPosition(k)).transpose();
    }
  }
  return log;
}

void Hide(MocapLog* log, int frame, int marker) {
  log->markers.block<1, 3>(frame, 3 * marker).setConstant(kNaN);
}

/// min over the sign of |q − q_expected| (q and −q are one rotation).
double QuatDistance(const Quat& q, const Quat& expected) {
  return std::min((q.coeffs() - expected.coeffs()).norm(), (q.coeffs() + expected.coeffs()).norm());
}

Quat FitQuat(const ClusterTrajectory& fit, int k) {
  return QuatFromWxyz(fit.q_wxyz.row(k).transpose());
}

/// The marker frame's definition (calib/marker_cluster.h), R_body_marker from three body-frame
/// markers: x along m1 − m0, z along x × (m2 − m0), y = z × x.
Mat3 GramSchmidt(const Vec3& m0, const Vec3& m1, const Vec3& m2) {
  const Vec3 x = (m1 - m0).normalized();
  const Vec3 z = x.cross(m2 - m0).normalized();
  Mat3 r;
  r << x, z.cross(x), z;
  return r;
}

MarkerClusterParams WithMethod(MarkerFitMethod method) {
  MarkerClusterParams p;
  p.method = method;
  return p;
}

TEST(MarkerClusterTest, ExactMarkersGiveTheExactHandDerivedFrameWithBothMethods) {
  const int n = 40;
  const MocapLog log = ExactLog(n);
  const std::vector<Vec3> expected_geometry = ClusterInMarkerFrame();
  std::vector<ClusterTrajectory> fits;
  for (MarkerFitMethod method : {MarkerFitMethod::kKabsch, MarkerFitMethod::kGramSchmidt}) {
    const ClusterTrajectory fit = FitMarkerCluster(log, WithMethod(method));
    SCOPED_TRACE(MarkerFitMethodName(method));
    ASSERT_EQ(fit.size(), n);
    EXPECT_EQ(fit.gaps, 0);
    EXPECT_EQ(fit.geometry.frames_used, n);
    EXPECT_LT(fit.geometry.rms_residual_m, 1e-12);
    ASSERT_EQ(fit.geometry.markers_m.size(), 4u);
    for (int i = 0; i < 4; ++i) {
      EXPECT_LT((fit.geometry.markers_m[i] - expected_geometry[i]).norm(), 1e-12) << i;
    }
    for (int k = 0; k < n; ++k) {
      EXPECT_EQ(fit.t[k], log.t[k]);
      EXPECT_EQ(fit.markers_used[k], 4);
      // q_mocap_marker = q_mocap_B ⊗ q_B_marker; the origin is marker 0.
      EXPECT_LT(QuatDistance(FitQuat(fit, k), BodyRotation(k, n) * kBodyMarker), 1e-12) << k;
      const Vec3 origin = BodyRotation(k, n) * BodyCluster()[0] + BodyPosition(k);
      EXPECT_LT((fit.position_m.row(k).transpose() - origin).norm(), 1e-12) << k;
      EXPECT_LT(fit.residual_rms_m[k], 1e-12) << k;
      EXPECT_NEAR(fit.q_wxyz.row(k).norm(), 1.0, 1e-12);
    }
    fits.push_back(fit);
  }
  // The two methods give the same frame, and both keep the sign continuous along the log.
  for (int k = 0; k < n; ++k) {
    EXPECT_LT((fits[0].q_wxyz.row(k) - fits[1].q_wxyz.row(k)).norm(), 1e-12) << k;
    if (k > 0) {
      EXPECT_GT(fits[0].q_wxyz.row(k).dot(fits[0].q_wxyz.row(k - 1)), 0.0) << k;
    }
  }
}

TEST(MarkerClusterTest, FramesWithTooFewMarkersAreGapsAndThreeMarkersStillFit) {
  const int n = 30;
  MocapLog log = ExactLog(n);
  Hide(&log, 5, 3);  // 3 visible, marker 3 missing
  Hide(&log, 6, 0);  // 3 visible, marker 0 missing: Gram–Schmidt cannot build its frame
  Hide(&log, 7, 1);  // 2 visible
  Hide(&log, 7, 2);
  for (int i = 0; i < 4; ++i) Hide(&log, 8, i);  // none visible
  const ClusterTrajectory kabsch = FitMarkerCluster(log);
  const ClusterTrajectory gs = FitMarkerCluster(log, WithMethod(MarkerFitMethod::kGramSchmidt));
  EXPECT_EQ(kabsch.markers_used[5], 3);
  EXPECT_EQ(kabsch.markers_used[6], 3);
  EXPECT_EQ(kabsch.markers_used[7], 2);
  EXPECT_EQ(kabsch.markers_used[8], 0);
  EXPECT_EQ(kabsch.gaps, 2);
  EXPECT_EQ(gs.gaps, 3);
  for (int k : {5, 6}) {
    EXPECT_LT(QuatDistance(FitQuat(kabsch, k), BodyRotation(k, n) * kBodyMarker), 1e-12) << k;
    // Marker 0 unseen: the origin still follows from the other three.
    const Vec3 origin = BodyRotation(k, n) * BodyCluster()[0] + BodyPosition(k);
    EXPECT_LT((kabsch.position_m.row(k).transpose() - origin).norm(), 1e-12) << k;
  }
  EXPECT_LT(QuatDistance(FitQuat(gs, 5), BodyRotation(5, n) * kBodyMarker), 1e-12);
  EXPECT_TRUE(gs.q_wxyz.row(6).array().isNaN().all());
  for (const ClusterTrajectory* fit : {&kabsch, &gs}) {
    for (int k : {7, 8}) {
      EXPECT_TRUE(fit->q_wxyz.row(k).array().isNaN().all()) << k;
      EXPECT_TRUE(fit->position_m.row(k).array().isNaN().all()) << k;
      EXPECT_TRUE(std::isnan(fit->residual_rms_m[k])) << k;
    }
  }
  // Demanding all four markers turns the three-marker frames into gaps too.
  MarkerClusterParams four;
  four.min_markers = 4;
  const ClusterTrajectory strict = FitMarkerCluster(log, four);
  EXPECT_EQ(strict.gaps, 4);
  EXPECT_TRUE(strict.q_wxyz.row(5).array().isNaN().all());
  EXPECT_FALSE(strict.q_wxyz.row(4).hasNaN());
}

TEST(MarkerClusterTest, GhostAndSwappedMarkersBecomeGapsAndStayOutOfTheGeometry) {
  const int n = 60;
  MocapLog log = ExactLog(n);
  // A ghost: marker 3 reported 5 cm off, also in the first frame (which would otherwise seed
  // the geometry); and markers 1 and 2 swapped in another frame.
  for (int k : {0, 20}) log.markers(k, 3 * 3 + 1) += 0.05;
  for (int a = 0; a < 3; ++a) std::swap(log.markers(40, 3 + a), log.markers(40, 6 + a));
  for (MarkerFitMethod method : {MarkerFitMethod::kKabsch, MarkerFitMethod::kGramSchmidt}) {
    SCOPED_TRACE(MarkerFitMethodName(method));
    const ClusterTrajectory fit = FitMarkerCluster(log, WithMethod(method));
    EXPECT_EQ(fit.gaps, 3);
    EXPECT_EQ(fit.geometry.frames_used, n - 3);
    for (int i = 0; i < 4; ++i) {
      EXPECT_LT((fit.geometry.markers_m[i] - ClusterInMarkerFrame()[i]).norm(), 1e-12) << i;
    }
    for (int k = 0; k < n; ++k) {
      const bool bad = k == 0 || k == 20 || k == 40;
      EXPECT_EQ(fit.q_wxyz.row(k).array().isNaN().all(), bad) << k;
      if (!bad) {
        EXPECT_LT(QuatDistance(FitQuat(fit, k), BodyRotation(k, n) * kBodyMarker), 1e-12) << k;
      }
    }
  }
  // A looser residual limit lets the ghost frames through (with a wrong-looking residual of
  // centimetres), so the limit is what made them gaps.
  MarkerClusterParams loose;
  loose.max_residual_m = 1.0;
  MocapLog ghost_only = ExactLog(n);
  ghost_only.markers(20, 3 * 3 + 1) += 0.05;
  const ClusterTrajectory through = FitMarkerCluster(ghost_only, loose);
  EXPECT_FALSE(through.q_wxyz.row(20).hasNaN());
  EXPECT_GT(through.residual_rms_m[20], 0.01);
}

TEST(MarkerClusterTest, NearlyCollinearVisibleMarkersAreGaps) {
  // Marker 3 lies 0.2 mm off the line through markers 0 and 1. With marker 2 unseen the other
  // three are 0.094 mm from collinear (the RMS of their centred offsets from the line,
  // (−2, −2, 4)/3 · 0.2 mm: sqrt(24/27) · 0.1 mm), below min_spread_m's 1 cm: a gap, however
  // well they fit.
  std::vector<Vec3> body = BodyCluster();
  body[3] = body[0] + Vec3(0.0002, 0.05, 0.0);
  const int n = 20;
  MocapLog log = ExactLog(n, body);
  for (int k = 10; k < 15; ++k) Hide(&log, k, 2);
  const ClusterTrajectory fit = FitMarkerCluster(log);
  EXPECT_EQ(fit.gaps, 5);
  for (int k = 0; k < n; ++k) {
    EXPECT_EQ(fit.q_wxyz.row(k).array().isNaN().all(), k >= 10 && k < 15) << k;
    EXPECT_EQ(fit.markers_used[k], k >= 10 && k < 15 ? 3 : 4);
  }
  // Below a 0.05 mm limit the same frames are fitted, and the exact data give the exact pose
  // (the rotation about the line is fixed by the 0.2 mm offset alone: ~1e-15 m / 2e-4 m).
  MarkerClusterParams fine;
  fine.min_spread_m = 5e-5;
  const ClusterTrajectory fitted = FitMarkerCluster(log, fine);
  EXPECT_EQ(fitted.gaps, 0);
  for (int k = 10; k < 15; ++k) {
    EXPECT_LT(QuatDistance(FitQuat(fitted, k), BodyRotation(k, n) * kBodyMarker), 1e-9) << k;
  }
  // Exactly collinear: still a gap at any positive limit.
  body[3] = body[0] + Vec3(0.0, 0.05, 0.0);
  MocapLog line = ExactLog(n, body);
  Hide(&line, 3, 2);
  fine.min_spread_m = 1e-9;
  EXPECT_TRUE(FitMarkerCluster(line, fine).q_wxyz.row(3).array().isNaN().all());
}

// The simulator's alignment procedure with 4 markers (0.3 mm noise) and dropouts made ten times
// as frequent as the default, so that frames with 2 and 3 visible markers occur.
class SimulatedClusterTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    sim::SimParams p = sim::DefaultSimParams(sim::Scenario::kAlignment);
    p.mocap.marker_gap_rate_per_s = 0.5;
    out_ = new sim::SimOutput(sim::RunScenario(sim::Scenario::kAlignment, 5, p));
  }
  static void TearDownTestSuite() {
    delete out_;
    out_ = nullptr;
  }

  /// The true q_mocap_marker of the simulator's marker frame at mocap frame r (without the
  /// orientation noise the simulator adds to its own q_wxyz column).
  static Quat TrueOrientation(int r) {
    const Alignment& al = out_->true_alignment;
    const double ti = al.MocapToImuTime(out_->mocap.t[r]);
    return (al.q_earth_mocap.conjugate() * out_->motion.OrientationAt(ti) * al.q_imu_marker)
        .normalized();
  }
  /// The true position of marker 0 in the mocap world (sim/mocap.h's marker model, with the
  /// ENU position interpolated between the truth's samples).
  static Vec3 TrueMarker0(int r) {
    const sim::MocapSetup& s = out_->mocap_setup;
    const Alignment& al = s.alignment;
    const sim::TrueMotion& m = out_->motion;
    const double ti = al.MocapToImuTime(out_->mocap.t[r]);
    const double rate = 1.0 / (m.t[1] - m.t[0]);
    const int k = std::min(static_cast<int>((ti - m.t[0]) * rate), m.size() - 2);
    const double a = (ti - m.t[k]) * rate;
    const Vec3 pos = ((1.0 - a) * m.pos_enu.row(k) + a * m.pos_enu.row(k + 1)).transpose();
    const Vec3 enu =
        pos + m.OrientationAt(ti) * (s.lever_arm_imu_m + al.q_imu_marker * s.markers_marker_m[0]);
    return al.q_earth_mocap.conjugate() * (enu - s.origin_enu_m);
  }
  /// R_truemarker_marker: the Gram–Schmidt frame of the true markers 0, 1, 2 in the
  /// simulator's marker frame, which is what the fitted frame is relative to the true one.
  static Quat TrueOffset() {
    const std::vector<Vec3>& g = out_->mocap_setup.markers_marker_m;
    return QuatFromMatrix(GramSchmidt(g[0], g[1], g[2]));
  }
  /// RMS angle (rad) by which the Gram–Schmidt frame of the true markers 0, 1, 2 moves when each
  /// of their nine coordinates carries independent noise of std `s`, m (first-order propagation,
  /// forward differences): how precisely a geometry averaged from frames fixes the marker frame.
  static double FrameAngleRms(double s) {
    const std::vector<Vec3>& g = out_->mocap_setup.markers_marker_m;
    const Mat3 r0 = GramSchmidt(g[0], g[1], g[2]);
    constexpr double kStep = 1e-7;  // m
    double var = 0.0;
    for (int c = 0; c < 9; ++c) {
      Vec3 m[3] = {g[0], g[1], g[2]};
      m[c / 3][c % 3] += kStep;
      const Vec3 d = So3Log(r0.transpose() * GramSchmidt(m[0], m[1], m[2])) / kStep;
      var += s * s * d.squaredNorm();
    }
    return std::sqrt(var);
  }
  static bool Seen(int r, int i) { return !out_->mocap.markers.block<1, 3>(r, 3 * i).hasNaN(); }

  static sim::SimOutput* out_;
};
sim::SimOutput* SimulatedClusterTest::out_ = nullptr;

TEST_F(SimulatedClusterTest, GeometryMatchesTheSimulatedCluster) {
  const MocapLog& log = out_->mocap;
  ASSERT_EQ(log.num_markers(), 4);
  int full = 0;
  for (int r = 0; r < log.size(); ++r) full += Seen(r, 0) && Seen(r, 1) && Seen(r, 2) && Seen(r, 3);
  ASSERT_GT(full, 1000);
  ASSERT_LT(full, MarkerClusterParams().max_geometry_frames);
  // All frames that see every marker, or 300 of them.
  for (int max_frames : {MarkerClusterParams().max_geometry_frames, 300}) {
    SCOPED_TRACE(max_frames);
    MarkerClusterParams p;
    p.max_geometry_frames = max_frames;
    const ClusterGeometry geo = EstimateClusterGeometry(log, p);
    // No frame is off by 5 mm with 0.3 mm noise.
    EXPECT_EQ(geo.frames_used, std::min(full, max_frames));
    // Residual of 4 noisy markers about their fitted rigid pose: 3 (4 − 2)/4 of the σ² per
    // axis each marker carries (12 coordinates, 6 pose unknowns; the geometry is essentially
    // exact), so sqrt(3 · 1/2) σ = 0.37 mm.
    const double sigma = out_->params.mocap.marker_noise_m;
    EXPECT_NEAR(geo.rms_residual_m, std::sqrt(1.5) * sigma, 0.05 * sigma);
    // The true markers in their Gram–Schmidt frame. The averaged markers carry about
    // σ_avg = σ / sqrt(frames_used) per axis, so marker i − marker 0 about √6 σ_avg (3D), and
    // the frame they define turns by FrameAngleRms(σ_avg), moving marker i by that times its
    // distance from marker 0; allow 3× the sum.
    const double sigma_avg = sigma / std::sqrt(static_cast<double>(geo.frames_used));
    const double frame_rms = FrameAngleRms(sigma_avg);
    const std::vector<Vec3>& g = out_->mocap_setup.markers_marker_m;
    const Mat3 r_true_marker = QuatToMatrix(TrueOffset());
    for (int i = 0; i < 4; ++i) {
      const Vec3 expected = r_true_marker.transpose() * (g[i] - g[0]);
      const double tol = 3.0 * (std::sqrt(6.0) * sigma_avg + frame_rms * expected.norm());
      EXPECT_LT((geo.markers_m[i] - expected).norm(), tol) << i;
    }
  }
}

TEST_F(SimulatedClusterTest, FittedFrameIsTheTrueFrameTimesAConstantOffsetWithinTheNoise) {
  const MocapLog& log = out_->mocap;
  const double sigma = out_->params.mocap.marker_noise_m;
  const ClusterTrajectory kabsch = FitMarkerCluster(log);
  const ClusterTrajectory gs = FitMarkerCluster(log, WithMethod(MarkerFitMethod::kGramSchmidt));
  const Quat expected_offset = TrueOffset();
  double rms_deg[2] = {0.0, 0.0};
  int idx = 0;
  for (const ClusterTrajectory* fit : {&kabsch, &gs}) {
    // The offset as the mean of q_true* ⊗ q_fit (signs aligned to the expected offset).
    Vec4 sum = Vec4::Zero();
    int m = 0;
    for (int r = 0; r < fit->size(); ++r) {
      if (fit->q_wxyz.row(r).hasNaN()) continue;
      Quat d = TrueOrientation(r).conjugate() * FitQuat(*fit, r);
      if (d.coeffs().dot(expected_offset.coeffs()) < 0.0) d.coeffs() = -d.coeffs();
      sum += d.coeffs();
      ++m;
    }
    ASSERT_GT(m, 3000);
    const Quat offset = Quat(sum.normalized()).normalized();
    double ss = 0.0;
    for (int r = 0; r < fit->size(); ++r) {
      if (fit->q_wxyz.row(r).hasNaN()) continue;
      const double a = AngleBetween(TrueOrientation(r) * offset, FitQuat(*fit, r));
      ss += a * a;
    }
    const double rms = std::sqrt(ss / m);
    rms_deg[idx] = rms * kRadToDeg;
    // The mean offset is the true one up to the marker frame's error in the averaged geometry
    // (FrameAngleRms of σ / sqrt(frames used); Kabsch only, but allowed for both) and the mean
    // of m frames' scatter (rms / sqrt(m)); allow 3× their RMS sum.
    const double frame_rms =
        FrameAngleRms(sigma / std::sqrt(static_cast<double>(fit->geometry.frames_used)));
    const double tol = 3.0 * std::hypot(frame_rms, rms / std::sqrt(static_cast<double>(m)));
    EXPECT_LT(AngleBetween(offset, expected_offset), tol) << idx;
    ++idx;
  }
  // Kabsch's first-order error: with the centred geometry c_i of the visible markers and
  // J = Σ (|c_i|² I − c_i c_iᵀ), the rotation error has covariance σ² J⁻¹, so the expected
  // squared angle of a frame is σ² trace(J⁻¹); averaged over the fitted frames.
  double expected_ss = 0.0;
  int m = 0;
  for (int r = 0; r < log.size(); ++r) {
    if (kabsch.q_wxyz.row(r).hasNaN()) continue;
    std::vector<Vec3> c;
    for (int i = 0; i < 4; ++i) {
      if (Seen(r, i)) c.push_back(kabsch.geometry.markers_m[i]);
    }
    Vec3 mean = Vec3::Zero();
    for (const Vec3& ci : c) mean += ci / static_cast<double>(c.size());
    Mat3 j = Mat3::Zero();
    for (const Vec3& ci : c) {
      const Vec3 d = ci - mean;
      j += d.squaredNorm() * Mat3::Identity() - d * d.transpose();
    }
    expected_ss += sigma * sigma * j.inverse().trace();
    ++m;
  }
  const double expected_deg = std::sqrt(expected_ss / m) * kRadToDeg;
  // The RMS of ~4000 frames × 3 axes is within a few % of its expectation.
  EXPECT_NEAR(rms_deg[0], expected_deg, 0.1 * expected_deg);
  // Gram–Schmidt uses three markers, and its x axis two of them: clearly worse.
  EXPECT_LT(rms_deg[0], 0.8 * rms_deg[1])
      << "kabsch " << rms_deg[0] << "°, gram-schmidt " << rms_deg[1] << "°";

  // The origin is marker 0: within one marker's noise (σ √3 = 0.52 mm RMS, which the fit
  // only improves by averaging) of its true position.
  double pos_ss = 0.0;
  m = 0;
  for (int r = 0; r < log.size(); ++r) {
    if (kabsch.q_wxyz.row(r).hasNaN()) continue;
    pos_ss += (kabsch.position_m.row(r).transpose() - TrueMarker0(r)).squaredNorm();
    ++m;
  }
  EXPECT_LT(std::sqrt(pos_ss / m), std::sqrt(3.0) * sigma);
}

TEST_F(SimulatedClusterTest, GapsAreExactlyTheFramesWithTooFewMarkers) {
  const MocapLog& log = out_->mocap;
  const ClusterTrajectory kabsch = FitMarkerCluster(log);
  const ClusterTrajectory gs = FitMarkerCluster(log, WithMethod(MarkerFitMethod::kGramSchmidt));
  int few = 0, three = 0, no_first_three = 0;
  for (int r = 0; r < log.size(); ++r) {
    int seen = 0;
    for (int i = 0; i < 4; ++i) seen += Seen(r, i);
    const bool gs_gap = !(Seen(r, 0) && Seen(r, 1) && Seen(r, 2));
    few += seen < 3;
    three += seen == 3;
    no_first_three += gs_gap;
    ASSERT_EQ(kabsch.markers_used[r], seen) << r;
    // The simulated cluster is never near collinear and its noise never reaches 5 mm, so
    // exactly the frames with fewer than 3 markers are gaps (as the simulator's own q_wxyz).
    ASSERT_EQ(kabsch.q_wxyz.row(r).array().isNaN().all(), seen < 3) << r;
    ASSERT_EQ(kabsch.q_wxyz.row(r).hasNaN(), seen < 3) << r;
    ASSERT_EQ(kabsch.position_m.row(r).hasNaN(), seen < 3) << r;
    ASSERT_EQ(log.q_wxyz.row(r).hasNaN(), seen < 3) << r;
    ASSERT_EQ(gs.q_wxyz.row(r).hasNaN(), gs_gap) << r;
    if (seen >= 3) {
      ASSERT_LT(kabsch.residual_rms_m[r], MarkerClusterParams().max_residual_m);
    }
  }
  // The raised dropout rate makes every case occur.
  EXPECT_GT(few, 10);
  EXPECT_GT(three, 100);
  EXPECT_GT(no_first_three, few);
  EXPECT_EQ(kabsch.gaps, few);
  EXPECT_EQ(gs.gaps, no_first_three);
}

TEST_F(SimulatedClusterTest, WithClusterOrientationReplacesOnlyTheOrientation) {
  const MocapLog& log = out_->mocap;
  const MocapLog fitted = WithClusterOrientation(log);
  const ClusterTrajectory fit = FitMarkerCluster(log);
  ASSERT_EQ(fitted.size(), log.size());
  EXPECT_EQ(fitted.t, log.t);
  EXPECT_TRUE(fitted.markers.cwiseEqual(log.markers).count() +
                  (fitted.markers.array().isNaN() && log.markers.array().isNaN()).count() ==
              log.markers.size());
  ASSERT_EQ(fitted.q_wxyz.rows(), log.size());
  for (int r = 0; r < log.size(); ++r) {
    ASSERT_EQ(fitted.q_wxyz.row(r).hasNaN(), fit.q_wxyz.row(r).hasNaN()) << r;
    if (!fit.q_wxyz.row(r).hasNaN()) {
      ASSERT_EQ(fitted.q_wxyz.row(r), fit.q_wxyz.row(r)) << r;
    }
  }
}

TEST(MarkerClusterTest, BadInputIsAnErrorNamingWhatIsWrong) {
  MocapLog no_markers;
  no_markers.t = VecX::LinSpaced(10, 0.0, 1.0);
  no_markers.q_wxyz = MatX4::Zero(10, 4);
  ExpectErrorContains([&] { FitMarkerCluster(no_markers); }, {"marker cluster", "no marker"});
  ExpectErrorContains([&] { EstimateClusterGeometry(no_markers); }, {"no marker"});

  const MocapLog good = ExactLog(10);
  MocapLog two = good;
  two.markers = good.markers.leftCols(6);
  ExpectErrorContains([&] { FitMarkerCluster(two); }, {"at least 3 markers", "has 2"});
  MocapLog ragged = good;
  ragged.markers = good.markers.leftCols(10);
  ExpectErrorContains([&] { FitMarkerCluster(ragged); }, {"10 marker columns"});
  MocapLog short_t = good;
  short_t.t = good.t.head(9);
  ExpectErrorContains([&] { FitMarkerCluster(short_t); }, {"9 timestamps", "10 rows"});

  MocapLog never_full = good;
  for (int k = 0; k < 10; ++k) Hide(&never_full, k, k % 4);
  ExpectErrorContains([&] { FitMarkerCluster(never_full); }, {"sees all 4 markers"});

  std::vector<Vec3> line = BodyCluster();
  line[2] = line[0] + Vec3(0.0, 0.05, 0.0);  // markers 0, 1, 2 collinear
  ExpectErrorContains([&] { FitMarkerCluster(ExactLog(10, line)); },
                      {"markers 0, 1, 2", "collinear"});

  auto expect_param_error = [&](MarkerClusterParams p, const std::string& key) {
    ExpectErrorContains([&] { FitMarkerCluster(good, p); }, {"marker cluster params", key});
    ExpectErrorContains([&] { EstimateClusterGeometry(good, p); }, {key});
  };
  MarkerClusterParams p;
  p.max_residual_m = kNaN;
  expect_param_error(p, "max_residual_m");
  p = {};
  p.max_residual_m = std::numeric_limits<double>::infinity();
  expect_param_error(p, "max_residual_m");
  p = {};
  p.min_spread_m = 0.0;
  expect_param_error(p, "min_spread_m");
  p = {};
  p.min_markers = 2;
  expect_param_error(p, "min_markers");
  p = {};
  p.geometry_iterations = 0;
  expect_param_error(p, "geometry_iterations");
  p = {};
  p.min_markers = 5;
  ExpectErrorContains([&] { FitMarkerCluster(good, p); }, {"min_markers = 5", "4 markers"});
}

TEST(MarkerClusterParamsTest, EveryKeyRoundTripsAndUnknownKeysAndNamesAreErrors) {
  const io::Json changed =
      testing::AllLeavesChanged(MarkerClusterParams(), {{"method", "gram_schmidt"}});
  testing::ExpectEveryKeyRoundTrips<MarkerClusterParams>(changed, "marker params");
  testing::ExpectUnknownKeysRejected<MarkerClusterParams>("marker params");
  testing::ExpectNoDuplicateKeys(MarkerClusterParams());
  EXPECT_EQ(io::WriteParams(MarkerClusterParams())["method"].get<std::string>(), "kabsch");
  ExpectErrorContains(
      [] { io::ParamsFromJson<MarkerClusterParams>(io::Json::parse(R"({"method": "svd"})"), "p"); },
      {"method", "kabsch", "gram_schmidt"});
  ExpectErrorContains(
      [] {
        io::ParamsFromJson<MarkerClusterParams>(io::Json::parse(R"({"min_markers": 2})"), "p");
      },
      {"min_markers"});
}

}  // namespace
}  // namespace mimu::calib
