// Marker clusters to orientation: the pose of a rigid cluster of ≥ 3 optical markers (a mocap
// log's m0_x, m0_y, m0_z, m1_x, ... columns, data/README.md) in every frame, with frames that
// cannot be fitted left as gaps (NaN), never guessed (issue 14).
//
// The marker frame. Origin at marker 0, x along m1 − m0, z along x × (m2 − m0), y = z × x: the
// Gram–Schmidt frame of markers 0, 1, 2, as the three-marker rigid body of Fan, Li, Liu 2018
// (Sensors 18:76, Section 3) defines one. Both methods below give this same frame, so they are
// interchangeable, and q_mocap_marker maps marker-frame vectors into the mocap world:
//   x_i(t) = R_mocap_marker(t) · g_i + p(t) + noise,   R_mocap_marker ↔ q_mocap_marker
// with g_i marker i's position in the marker frame (ClusterGeometry) and p(t) the marker-frame
// origin (marker 0) in the mocap world (core/types.h MocapLog, Alignment).
//
// Methods
//   kKabsch: a least-squares rigid fit of the geometry to the frame's visible markers
//     (Kabsch 1976, Acta Cryst. A32:922; the proper-rotation fix of Umeyama 1991, IEEE PAMI
//     13:376, Eq. 39–43): minimise Σ_i |R g_i + p − x_i|² over the visible i. Uses every seen
//     marker, so it averages the marker noise and survives the loss of any marker while ≥
//     min_markers remain.
//   kGramSchmidt: the frame built from markers 0, 1, 2 of the frame alone (the paper's
//     construction); the other markers only enter the residual check. Needs markers 0, 1, 2.
//
// The geometry g_i is estimated from the log itself (EstimateClusterGeometry): from the frames
// that see every marker, by generalized Procrustes analysis (Gower 1975, Psychometrika 40:33):
// start from one such frame, align every such frame to the current geometry by Kabsch, average
// the aligned frames, repeat; then express the average in its own Gram–Schmidt frame. The start
// is the first such frame whose inter-marker distances agree with their medians over the log,
// and frames fitting the current geometry worse than max_residual_m stay out of the average, so
// a ghost or swapped marker does not bend the geometry.
#ifndef MIMU_CALIB_MARKER_CLUSTER_H_
#define MIMU_CALIB_MARKER_CLUSTER_H_

#include <Eigen/Core>
#include <vector>

#include "core/params.h"
#include "core/types.h"

namespace mimu::calib {

/// How a frame's orientation is computed from its markers.
enum class MarkerFitMethod {
  kKabsch,       ///< "kabsch": least-squares rigid fit of the geometry to the visible markers
  kGramSchmidt,  ///< "gram_schmidt": the frame of markers 0, 1, 2 (Fan et al. 2018, Section 3)
};
/// "kabsch", "gram_schmidt".
const io::Choices<MarkerFitMethod>& MarkerFitMethodChoices();
const char* MarkerFitMethodName(MarkerFitMethod method);

struct MarkerClusterParams {
  /// Per-frame method; default kabsch (uses every visible marker: lower noise, fewer gaps).
  MarkerFitMethod method = MarkerFitMethod::kKabsch;
  /// A frame with fewer visible markers is a gap; default 3, the fewest that fix a rigid pose
  /// (>= 3).
  int min_markers = 3;
  /// A frame whose RMS fit residual (distance of its visible markers from the fitted geometry)
  /// exceeds this is a gap, m; default 0.005: over ten times the 0.4 mm that 0.3 mm marker
  /// noise leaves, far below what a swapped or ghost marker leaves (centimetres). For
  /// gram_schmidt the geometry is placed at the frame markers 0, 1, 2 define, so every visible
  /// marker counts. Full frames above it do not enter the geometry estimate either.
  double max_residual_m = 0.005;
  /// A frame whose markers used for the pose (the visible ones for kabsch, 0, 1, 2 for
  /// gram_schmidt) are closer to collinear than this is a gap, m. The measure is their RMS
  /// spread along their second principal direction (the second singular value of the centred
  /// positions over sqrt(n)), 0 for collinear markers, whose rotation about their line is
  /// undetermined. Default 0.01: a cluster a few cm across sits well above it. The estimated
  /// geometry must also keep marker 2 at least this far from the line through markers 0 and 1.
  double min_spread_m = 0.01;
  /// Generalized Procrustes rounds for the geometry (align all full frames, average); default
  /// 3: the first removes the starting frame's noise, the next ones change it by far less than
  /// the noise.
  int geometry_iterations = 3;
  /// At most this many frames with every marker visible (evenly strided over the log) enter
  /// the geometry estimate; default 5000: their average is then accurate to σ/70 (σ the marker
  /// noise), far below any frame's own error, at a cost that stays bounded on long logs.
  int max_geometry_frames = 5000;

  template <class V>
  void Visit(V& v) {
    v.OneOf("method", MarkerFitMethodChoices(), &method);
    v("min_markers", &min_markers, io::AtLeast(3));
    v("max_residual_m", &max_residual_m, io::Positive());
    v("min_spread_m", &min_spread_m, io::Positive());
    v("geometry_iterations", &geometry_iterations, io::AtLeast(1));
    v("max_geometry_frames", &max_geometry_frames, io::AtLeast(1));
  }
};

/// Marker positions of the rigid cluster in the marker frame (the Gram–Schmidt frame of markers
/// 0, 1, 2: markers_m[0] = 0, markers_m[1] on +x, markers_m[2] in the x-y plane with y > 0), m.
struct ClusterGeometry {
  std::vector<Vec3> markers_m;  ///< one per marker column triple of the log, in its order
  /// Frames with every marker visible that entered the estimate (at most max_geometry_frames;
  /// not those beyond max_residual_m).
  int frames_used = 0;
  /// RMS distance of those frames' markers from the fitted geometry (each frame fitted by
  /// Kabsch), m.
  double rms_residual_m = 0.0;
};

/// The cluster's pose per mocap frame.
struct ClusterTrajectory {
  VecX t;  ///< the log's mocap timestamps, s
  /// q_mocap_marker per frame, rows [w, x, y, z] (file order): maps marker-frame vectors into
  /// the mocap world. Its sign follows the previous fitted frame (continuous along the log, as
  /// the simulator writes it). NaN row = gap.
  MatX4 q_wxyz;
  MatX3 position_m;     ///< marker-frame origin (marker 0) in the mocap world, m; NaN = gap
  VecX residual_rms_m;  ///< RMS distance of the visible markers from the fit, m; NaN = gap
  Eigen::VectorXi markers_used;  ///< visible markers per frame (including gap frames)
  int gaps = 0;                  ///< frames that became NaN
  ClusterGeometry geometry;      ///< the geometry the frames were fitted with

  int size() const { return static_cast<int>(t.size()); }
};

/// The cluster geometry from the frames of `log` that see every marker (see above). Throws
/// mimu::Error when the log has no marker columns, fewer than 3 markers, no frame with all
/// markers visible (or none within max_residual_m of the geometry), when markers 0, 1, 2 of the
/// estimate are nearly collinear (the marker frame is undefined), or a parameter is out of range
/// or not finite.
ClusterGeometry EstimateClusterGeometry(const MocapLog& log, const MarkerClusterParams& p = {});

/// Every frame's pose with the geometry EstimateClusterGeometry(log, p) finds. A frame is a gap
/// (NaN in q_wxyz, position_m, residual_rms_m) when it sees fewer than min_markers markers (for
/// gram_schmidt: also when one of markers 0, 1, 2 is not seen), when the markers it uses are
/// closer to collinear than min_spread_m, or when its RMS residual exceeds max_residual_m. Throws
/// as EstimateClusterGeometry, and when min_markers exceeds the log's markers.
ClusterTrajectory FitMarkerCluster(const MocapLog& log, const MarkerClusterParams& p = {});

/// The log with q_wxyz replaced by FitMarkerCluster(log, p)'s q_mocap_marker (NaN rows for its
/// gaps; t and markers kept), for code that reads orientations.
MocapLog WithClusterOrientation(const MocapLog& log, const MarkerClusterParams& p = {});

}  // namespace mimu::calib

#endif  // MIMU_CALIB_MARKER_CLUSTER_H_
