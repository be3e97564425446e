#include "calib/marker_cluster.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"

namespace mimu::calib {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// A rigid pose needs three non-collinear markers.
constexpr int kMinClusterMarkers = 3;
/// At most this many full frames (evenly strided) enter the median inter-marker distances that
/// pick the geometry's starting frame: the median of a thousand frames is already far more
/// precise than one frame's noise.
constexpr int kMaxMedianFrames = 1000;

using Mat3X = Eigen::Matrix3Xd;

const char* const kWhere = "marker cluster";

bool Visible(const Eigen::MatrixXd& markers, int row, int i) {
  return std::isfinite(markers(row, 3 * i)) && std::isfinite(markers(row, 3 * i + 1)) &&
         std::isfinite(markers(row, 3 * i + 2));
}

Vec3 MarkerAt(const Eigen::MatrixXd& markers, int row, int i) {
  return Vec3(markers(row, 3 * i), markers(row, 3 * i + 1), markers(row, 3 * i + 2));
}

/// x ≈ R g + p.
struct RigidPose {
  Mat3 R = Mat3::Identity();
  Vec3 p = Vec3::Zero();
};

/// The least-squares rigid fit of the first n columns of g (marker frame) to those of x (mocap
/// world): argmin over R ∈ SO(3), p of Σ |R g_i + p − x_i|² (Kabsch 1976). With the centred
/// columns g̃_i, x̃_i and H = Σ g̃_i x̃_iᵀ = U S Vᵀ, R = V diag(1, 1, d) Uᵀ with d = sign det(V Uᵀ):
/// the proper rotation also for a reflected or rank-2 (three markers, planar) H (Umeyama 1991,
/// Eq. 39–43), and p = x̄ − R ḡ. Fixed-size SVD: no heap allocation.
RigidPose Kabsch(const Mat3X& g, const Mat3X& x, int n) {
  const Vec3 g_mean = g.leftCols(n).rowwise().mean();
  const Vec3 x_mean = x.leftCols(n).rowwise().mean();
  Mat3 h = Mat3::Zero();
  for (int i = 0; i < n; ++i) h.noalias() += (g.col(i) - g_mean) * (x.col(i) - x_mean).transpose();
  const Eigen::JacobiSVD<Mat3> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Mat3& u = svd.matrixU();
  const Mat3& v = svd.matrixV();
  Mat3 d = Mat3::Identity();
  if (u.determinant() * v.determinant() < 0.0) d(2, 2) = -1.0;
  RigidPose pose;
  pose.R = v * d * u.transpose();
  pose.p = x_mean - pose.R * g_mean;
  return pose;
}

/// Σ |R g_i + p − x_i|² over the first n columns.
double SquaredResidual(const RigidPose& pose, const Mat3X& g, const Mat3X& x, int n) {
  double ss = 0.0;
  for (int i = 0; i < n; ++i) ss += (pose.R * g.col(i) + pose.p - x.col(i)).squaredNorm();
  return ss;
}

/// The RMS spread of the first n columns along their second principal direction, m: the second
/// singular value of the centred positions over sqrt(n) (0 when they are collinear).
double Spread(const Mat3X& x, int n) {
  const Vec3 mean = x.leftCols(n).rowwise().mean();
  Mat3 scatter = Mat3::Zero();
  for (int i = 0; i < n; ++i) {
    const Vec3 c = x.col(i) - mean;
    scatter.noalias() += c * c.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Mat3> es;
  es.computeDirect(scatter, Eigen::EigenvaluesOnly);  // ascending
  return std::sqrt(std::max(0.0, es.eigenvalues()[1]) / n);
}

/// The Gram–Schmidt frame of three markers (Fan et al. 2018, Section 3): columns x along
/// m1 − m0, z along x × (m2 − m0), y = z × x, i.e. R_world_marker. The caller makes sure the
/// markers are not collinear.
Mat3 GramSchmidtFrame(const Vec3& m0, const Vec3& m1, const Vec3& m2) {
  const Vec3 x = (m1 - m0).normalized();
  const Vec3 z = x.cross(m2 - m0).normalized();
  Mat3 r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  return r;
}

void ValidateInput(const MocapLog& log, const MarkerClusterParams& p) {
  io::CheckParams(p, std::string(kWhere) + " params");
  const Eigen::Index cols = log.markers.cols();
  if (cols == 0) {
    throw Error(std::string(kWhere) +
                ": the mocap log has no marker columns (m0_x, m0_y, m0_z, m1_x, ...)");
  }
  if (cols % 3 != 0) {
    throw Error(std::string(kWhere) + ": the mocap log has " + std::to_string(cols) +
                " marker columns, not three per marker");
  }
  if (log.num_markers() < kMinClusterMarkers) {
    throw Error(std::string(kWhere) + ": a rigid cluster needs at least " +
                std::to_string(kMinClusterMarkers) + " markers, the mocap log has " +
                std::to_string(log.num_markers()));
  }
  if (log.markers.rows() != log.t.size()) {
    throw Error(std::string(kWhere) + ": the mocap log has " + std::to_string(log.t.size()) +
                " timestamps but " + std::to_string(log.markers.rows()) + " rows of markers");
  }
}

/// The first full frame whose inter-marker distances all lie within `tolerance` of their
/// medians over the full frames (or, if none does, the one closest to them): a start that a
/// ghost or swapped marker in the log's first full frame cannot spoil.
int StartFrame(const Eigen::MatrixXd& markers, const std::vector<int>& full, int nm,
               double tolerance) {
  const int nf = static_cast<int>(full.size());
  const int stride = std::max(1, nf / kMaxMedianFrames);
  std::vector<double> d;
  Eigen::VectorXd median(nm * (nm - 1) / 2);
  int pair = 0;
  for (int i = 0; i < nm; ++i) {
    for (int j = i + 1; j < nm; ++j, ++pair) {
      d.clear();
      for (int k = 0; k < nf; k += stride) {
        d.push_back((MarkerAt(markers, full[k], i) - MarkerAt(markers, full[k], j)).norm());
      }
      std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
      median[pair] = d[d.size() / 2];
    }
  }
  int best = full[0];
  double best_dev = std::numeric_limits<double>::infinity();
  for (int k = 0; k < nf; ++k) {
    double dev = 0.0;
    pair = 0;
    for (int i = 0; i < nm; ++i) {
      for (int j = i + 1; j < nm; ++j, ++pair) {
        const double dij = (MarkerAt(markers, full[k], i) - MarkerAt(markers, full[k], j)).norm();
        dev = std::max(dev, std::abs(dij - median[pair]));
      }
    }
    if (dev <= tolerance) return full[k];
    if (dev < best_dev) {
      best_dev = dev;
      best = full[k];
    }
  }
  return best;
}

/// EstimateClusterGeometry on validated input.
ClusterGeometry EstimateGeometry(const MocapLog& log, const MarkerClusterParams& p) {
  const Eigen::MatrixXd& markers = log.markers;
  const int nm = log.num_markers();
  const int n = static_cast<int>(markers.rows());
  std::vector<int> all_seen;
  for (int r = 0; r < n; ++r) {
    bool all = true;
    for (int i = 0; i < nm && all; ++i) all = Visible(markers, r, i);
    if (all) all_seen.push_back(r);
  }
  if (all_seen.empty()) {
    std::ostringstream os;
    os << kWhere << ": none of the mocap log's " << n << " frames sees all " << nm
       << " markers (the cluster geometry is estimated from such frames)";
    throw Error(os.str());
  }
  // The frames the estimate uses: all of them, or max_geometry_frames evenly strided.
  std::vector<int> full;
  const size_t max_frames = static_cast<size_t>(p.max_geometry_frames);
  if (all_seen.size() <= max_frames) {
    full = std::move(all_seen);
  } else {
    for (size_t k = 0; k < max_frames; ++k)
      full.push_back(all_seen[k * all_seen.size() / max_frames]);
  }

  auto load = [&](int row, Mat3X* x) {
    for (int i = 0; i < nm; ++i) x->col(i) = MarkerAt(markers, row, i);
  };
  // Generalized Procrustes: the geometry lives in an arbitrary frame centred on its centroid
  // until the end; each round aligns every full frame to it (x ≈ R g + p, so the frame in the
  // geometry's coordinates is Rᵀ (x − p)) and averages those within max_residual_m.
  Mat3X geo(3, nm), x(3, nm), sum(3, nm);
  load(StartFrame(markers, full, nm, p.max_residual_m), &geo);
  geo.colwise() -= Vec3(geo.rowwise().mean());
  const double max_ss = p.max_residual_m * p.max_residual_m * nm;
  std::vector<char> used(full.size(), 0);
  int frames_used = 0;
  for (int round = 0; round < p.geometry_iterations; ++round) {
    sum.setZero();
    frames_used = 0;
    for (size_t k = 0; k < full.size(); ++k) {
      load(full[k], &x);
      const RigidPose pose = Kabsch(geo, x, nm);
      used[k] = SquaredResidual(pose, geo, x, nm) <= max_ss;
      if (!used[k]) continue;
      for (int i = 0; i < nm; ++i) sum.col(i) += pose.R.transpose() * (x.col(i) - pose.p);
      ++frames_used;
    }
    if (frames_used == 0) {
      std::ostringstream os;
      os << kWhere << ": of the " << full.size() << " frames that see all " << nm
         << " markers, none fits a common rigid geometry within max_residual_m = "
         << p.max_residual_m << " m";
      throw Error(os.str());
    }
    geo = sum / frames_used;
    geo.colwise() -= Vec3(geo.rowwise().mean());
  }

  // The marker frame: the Gram–Schmidt frame of the averaged markers 0, 1, 2.
  const Vec3 g0 = geo.col(0), g1 = geo.col(1), g2 = geo.col(2);
  const double d01 = (g1 - g0).norm();
  const double line_distance = d01 > 0.0 ? (g1 - g0).cross(g2 - g0).norm() / d01 : 0.0;
  if (d01 < p.min_spread_m || line_distance < p.min_spread_m) {
    std::ostringstream os;
    os << kWhere << ": markers 0, 1, 2 of the cluster geometry are nearly collinear (marker 1 is "
       << d01 << " m from marker 0, marker 2 is " << line_distance
       << " m from their line; min_spread_m = " << p.min_spread_m
       << " m), so they do not define the marker frame";
    throw Error(os.str());
  }
  const Mat3 r_frame = GramSchmidtFrame(g0, g1, g2);  // R_geo_marker
  ClusterGeometry out;
  for (int i = 0; i < nm; ++i) out.markers_m.push_back(r_frame.transpose() * (geo.col(i) - g0));
  out.frames_used = frames_used;

  // Residual of the averaged frames against the final geometry.
  double ss = 0.0;
  for (size_t k = 0; k < full.size(); ++k) {
    if (!used[k]) continue;
    load(full[k], &x);
    ss += SquaredResidual(Kabsch(geo, x, nm), geo, x, nm);
  }
  out.rms_residual_m = std::sqrt(ss / (static_cast<double>(frames_used) * nm));
  return out;
}

}  // namespace

const io::Choices<MarkerFitMethod>& MarkerFitMethodChoices() {
  static const io::Choices<MarkerFitMethod> kChoices = {
      {"kabsch", MarkerFitMethod::kKabsch}, {"gram_schmidt", MarkerFitMethod::kGramSchmidt}};
  return kChoices;
}

const char* MarkerFitMethodName(MarkerFitMethod method) {
  for (const auto& c : MarkerFitMethodChoices()) {
    if (c.second == method) return c.first;
  }
  return "?";
}

ClusterGeometry EstimateClusterGeometry(const MocapLog& log, const MarkerClusterParams& p) {
  ValidateInput(log, p);
  return EstimateGeometry(log, p);
}

ClusterTrajectory FitMarkerCluster(const MocapLog& log, const MarkerClusterParams& p) {
  ValidateInput(log, p);
  const int nm = log.num_markers();
  if (p.min_markers > nm) {
    std::ostringstream os;
    os << kWhere << ": min_markers = " << p.min_markers << " exceeds the mocap log's " << nm
       << " markers (every frame would be a gap)";
    throw Error(os.str());
  }
  ClusterTrajectory out;
  out.geometry = EstimateGeometry(log, p);
  const Eigen::MatrixXd& markers = log.markers;
  const int n = static_cast<int>(markers.rows());
  out.t = log.t;
  out.q_wxyz.resize(n, 4);
  out.position_m.resize(n, 3);
  out.residual_rms_m.resize(n);
  out.markers_used.resize(n);

  Mat3X geo(3, nm);
  for (int i = 0; i < nm; ++i) geo.col(i) = out.geometry.markers_m[i];
  // The visible markers of a frame, compacted: column c of g (marker frame) and x (mocap
  // world) is the same marker. Allocated once for the whole log.
  Mat3X g(3, nm), x(3, nm);
  const bool gram_schmidt = p.method == MarkerFitMethod::kGramSchmidt;
  Quat previous = Quat::Identity();
  bool have_previous = false;
  for (int r = 0; r < n; ++r) {
    int seen = 0;
    bool first_three = true;  // markers 0, 1, 2 seen (then they are columns 0, 1, 2)
    for (int i = 0; i < nm; ++i) {
      if (!Visible(markers, r, i)) {
        if (i < 3) first_three = false;
        continue;
      }
      g.col(seen) = geo.col(i);
      x.col(seen) = MarkerAt(markers, r, i);
      ++seen;
    }
    out.markers_used[r] = seen;
    bool ok = seen >= p.min_markers && (!gram_schmidt || first_three);
    // The markers that fix the pose must span a plane.
    if (ok) ok = Spread(x, gram_schmidt ? 3 : seen) >= p.min_spread_m;
    RigidPose pose;
    double rms = kNaN;
    if (ok) {
      if (gram_schmidt) {
        pose.R = GramSchmidtFrame(x.col(0), x.col(1), x.col(2));
        pose.p = x.col(0);
      } else {
        pose = Kabsch(g, x, seen);
      }
      rms = std::sqrt(SquaredResidual(pose, g, x, seen) / seen);
      ok = rms <= p.max_residual_m;
    }
    if (!ok) {
      out.q_wxyz.row(r).setConstant(kNaN);
      out.position_m.row(r).setConstant(kNaN);
      out.residual_rms_m[r] = kNaN;
      ++out.gaps;
      continue;
    }
    Quat q = QuatFromMatrix(pose.R);
    if (have_previous && q.coeffs().dot(previous.coeffs()) < 0.0) q.coeffs() = -q.coeffs();
    previous = q;
    have_previous = true;
    out.q_wxyz.row(r) << q.w(), q.x(), q.y(), q.z();
    out.position_m.row(r) = pose.p.transpose();
    out.residual_rms_m[r] = rms;
  }
  return out;
}

MocapLog WithClusterOrientation(const MocapLog& log, const MarkerClusterParams& p) {
  MocapLog out = log;
  out.q_wxyz = FitMarkerCluster(log, p).q_wxyz;
  return out;
}

}  // namespace mimu::calib
