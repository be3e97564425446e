// Scoring an alignment against the simulator's truth (issue 14's figures).
#ifndef MIMU_EVAL_ALIGNMENT_SCORING_H_
#define MIMU_EVAL_ALIGNMENT_SCORING_H_

#include <string>

#include "calib/alignment.h"
#include "sim/scenarios.h"

namespace mimu::eval {

/// Errors of an estimated alignment against the simulator's truth. The body rotation is
/// compared as the IMU-to-mocap-world rotation q_mocap_marker ⊗ q_imu_marker*, so that an
/// orientation fitted from markers (whose marker frame is the cluster's own, not the
/// simulator's) is scored on the same footing as the mocap's quaternions: the chordal mean over
/// the IMU samples of q_mocap_imu,est(t)* ⊗ q_mocap_imu,true(t), both read at the true mocap
/// time, so the time error does not enter it.
struct AlignmentErrors {
  double body_deg = 0.0;         ///< angle of the mean body error rotation
  double body_scatter_deg = 0;   ///< RMS per-sample angle around it (mocap noise)
  double time_offset_ms = 0.0;   ///< τ − τ_true, ms
  double clock_drift_ppm = 0.0;  ///< ε − ε_true, ppm
  double world_tilt_deg = 0.0;   ///< inclination part of q_earth_mocap,est ⊗ q_earth_mocap,true*
  double world_heading_deg = 0.0;  ///< its heading part
  /// The aligned reference against the true orientation, RMS total angle over the samples where
  /// it exists, deg.
  double reference_rms_deg = 0.0;
};

AlignmentErrors CompareAlignment(const calib::AlignmentResult& est, const sim::SimOutput& sim);

/// One line, e.g. "body 0.031°, time +0.12 ms, drift +0.8 ppm, tilt 0.02°, heading 0.10°".
std::string FormatAlignmentErrors(const AlignmentErrors& e);

}  // namespace mimu::eval

#endif  // MIMU_EVAL_ALIGNMENT_SCORING_H_
