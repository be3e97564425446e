// The pages of `mimu evaluate ... --out-dir` and `mimu report` (eval/report.h draws them):
// which plots and tables an evaluation shows, and the per-sample series kept for them while
// the methods run (binned to a few hundred points, so a report of 14 trials stays small).
#ifndef MIMU_EVAL_EVALUATION_REPORT_H_
#define MIMU_EVAL_EVALUATION_REPORT_H_

#include <map>
#include <string>
#include <vector>

#include "core/io/broad_mat.h"
#include "core/io/csv.h"
#include "core/types.h"
#include "eval/report.h"
#include "eval/results.h"
#include "sim/scenarios.h"

namespace mimu::eval {

/// Points per time-series plot (bins of consecutive samples). Default 600: the eye cannot
/// separate more on a 900-pixel-wide plot.
inline constexpr int kReportPoints = 600;

/// Series of the BROAD trials for the report. Add() is not thread-safe (call it serialised).
class BroadReportSeries {
 public:
  /// One method's estimate of one trial: its heading and inclination errors against the
  /// trial's optical reference over time; the smoother's estimate (mag_disturbed column) also
  /// sets the shading of the trial's field plot.
  void Add(const io::BroadTrial& trial, const std::string& method, const Trajectory& estimate);
  /// Summary bars, the reference-quality scatter (when r has it), then one section per trial.
  std::vector<report::Section> Sections(const BroadResults& r) const;

 private:
  struct Trial {
    report::Plot field, heading, inclination;
  };
  std::map<std::string, Trial> trials_;
};

/// Series of the paper tests (the first seed of each) for the report.
class PaperReportSeries {
 public:
  /// Kept only for `seed` == the first seed seen per test.
  void Add(const sim::SimOutput& sim, const std::string& method, const Trajectory& estimate);
  /// Ratings and figure tables, error bars per test, reference quality, then one section per
  /// test: field and dip with the disturbed stretches shaded, yaw and its error, roll/pitch
  /// errors per method (Figures 8–14 of the paper).
  std::vector<report::Section> Sections(const PaperEvaluation& e) const;

 private:
  struct Test {
    uint64_t seed = 0;
    report::Plot field, yaw, yaw_error, tilt_error;
  };
  std::map<std::string, Test> tests_;
};

/// The page of one smoothed log (`mimu report`): Euler angles, gyro bias (when the trajectory
/// has it), field magnitude and dip with the smoother's mag_disturbed stretches shaded, the
/// disturbance and rest flags, and the orientation's 1-sigma per earth axis from a knot
/// covariance file (`mimu smooth --covariance`: t, cov_xx, cov_yy, cov_zz used; null: none).
/// `summary` (`mimu smooth --summary`; null JSON: none) is shown as a table of its scalar
/// entries. Throws mimu::Error when the trajectory is not on the log's timestamps.
std::vector<report::Section> TrajectoryReportSections(const Trajectory& trajectory,
                                                      const ImuLog& imu,
                                                      const nlohmann::json& summary,
                                                      const io::CsvTable* covariance);

}  // namespace mimu::eval

#endif  // MIMU_EVAL_EVALUATION_REPORT_H_
