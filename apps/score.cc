// `mimu score`: orientation error metrics of an estimate against a reference trajectory.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <utility>

#include "apps/commands.h"
#include "core/error.h"
#include "core/io/broad_mat.h"
#include "core/io/csv.h"
#include "core/signal.h"
#include "eval/aligned_scoring.h"
#include "eval/metrics.h"
#include "eval/tables.h"

namespace mimu::apps {
namespace {

/// Timestamps that went through decimal text may differ in the last digits only.
constexpr double kSameTimestampTolerance_s = 1e-9;

struct ScoreCliOptions {
  std::string estimate;
  std::string reference;
  std::string imu;
  std::string mask = "auto";
  bool remove_heading_offset = false;
  bool remove_time_offset = false;
  bool aligned = false;
  bool json = false;
  bool strict = false;  ///< --strict: plausibility findings are errors
};

void Run(const ScoreCliOptions& opt) {
  const Trajectory est = io::ReadTrajectoryCsv(opt.estimate);
  const Trajectory ref_raw = io::ReadTrajectoryCsv(opt.reference);
  // Scores are evaluated on the estimate's timestamps; the reference is resampled (slerp, gaps
  // stay gaps) and its movement flag carried by the nearer sample.
  Trajectory ref = ResampleOrientation(ref_raw, est.t);
  if (opt.mask != "movement" && opt.mask != "all" && opt.mask != "auto") {
    throw Error("--mask must be 'auto', 'movement' or 'all', got '" + opt.mask + "'");
  }
  ImuLog imu;
  if (!opt.imu.empty()) {
    imu = ReadImuChecked(opt.imu, opt.strict);
    if (imu.size() != est.size() ||
        !((imu.t - est.t).cwiseAbs().maxCoeff() <= kSameTimestampTolerance_s)) {
      throw Error(opt.imu + ": --imu must be on the estimate's timestamps (" +
                  std::to_string(imu.size()) + " samples vs " + std::to_string(est.size()) +
                  " in " + opt.estimate + ")");
    }
  }
  const bool movement =
      opt.mask == "movement" || (opt.mask == "auto" && ref_raw.extra.Has("movement"));
  VecX mask;
  if (movement) {
    eval::MovementMask(ref_raw, opt.reference);  // error if the column is missing
    mask = eval::MovementMask(ref, opt.reference);
  }
  // --remove-time-offset / --aligned: the estimate lives on the IMU's time base, so it is
  // compared with the reference at the instants its samples describe, t_k − lag
  // (eval/aligned_scoring.h); --aligned also removes the constant rotations.
  double time_offset_s = 0.0;
  Trajectory scored = est;
  eval::ScoringAlignment aligned;
  if (opt.remove_time_offset || opt.aligned) {
    if (opt.imu.empty()) {
      throw Error(std::string(opt.aligned ? "--aligned" : "--remove-time-offset") +
                  " needs --imu (the gyro log)");
    }
    imu.t = est.t;  // equal within kSameTimestampTolerance_s
    const std::string name = opt.imu + ": " + (opt.aligned ? "--aligned" : "--remove-time-offset") +
                             " against " + opt.reference;
    if (opt.aligned) {
      aligned = eval::AlignForScoring(imu, est, ref, ref_raw, mask, name);
      ref = aligned.reference;
      scored = aligned.fit.corrected;
      time_offset_s = aligned.lag.offset_s;
    } else {
      eval::ReferenceAtLag at = eval::ReadReferenceAtImuLag(imu, ref, ref_raw, mask, name);
      ref = std::move(at.reference);
      time_offset_s = at.lag.offset_s;
    }
    if (movement) mask = eval::MovementMask(ref, opt.reference);
  }
  // ω for the static/dynamic split: the gyro log when given (the paper's choice), else the
  // resampled reference's own rotation rate.
  MatX3 omega = AngularVelocityFromOrientation(ref);
  if (!opt.imu.empty()) omega = imu.gyr;
  eval::ScoreOptions so;
  so.remove_heading_offset = opt.remove_heading_offset;
  eval::OrientationMetrics m = eval::ScoreOrientation(scored, ref, mask, omega, so);
  m.time_offset_removed = opt.remove_time_offset || opt.aligned;
  m.time_offset_s = time_offset_s;
  if (opt.aligned) {
    m.constant_rotations_removed = true;
    m.earth_rotation_deg = aligned.fit.earth_rotvec * kRadToDeg;
    m.sensor_rotation_deg = aligned.fit.sensor_rotvec * kRadToDeg;
  }
  if (m.all.samples == 0) {
    throw Error(opt.estimate + ": no sample could be scored against " + opt.reference +
                " (no overlap in time, or the mask/reference select nothing)");
  }
  if (opt.json) {
    std::cout << m.ToJson().dump(2) << "\n";
  } else {
    std::cout << eval::FormatMetricsReport(m);
  }
}

void Register(CLI::App& app) {
  auto opt = std::make_shared<ScoreCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "score", "Score an estimated trajectory against a reference (BROAD and paper metrics)");
  cmd->add_option("--estimate", opt->estimate, "estimated trajectory CSV (t,qw,qx,qy,qz,...)")
      ->required();
  cmd->add_option("--reference", opt->reference,
                  "reference trajectory CSV; resampled onto the estimate's timestamps")
      ->required();
  cmd->add_option("--imu", opt->imu,
                  "IMU log (CSV or .mat) on the estimate's timestamps: its gyro splits "
                  "static/dynamic samples (default: the reference's rotation rate)");
  cmd->add_option("--mask", opt->mask,
                  "samples to score: 'movement' (reference column movement == 1), 'all', or "
                  "'auto' (movement when the reference has that column, else all)")
      ->capture_default_str();
  cmd->add_flag("--remove-heading-offset", opt->remove_heading_offset,
                "remove a constant heading offset first (6-axis estimates); reports it");
  cmd->add_flag("--remove-time-offset", opt->remove_time_offset,
                "estimate the IMU's lag behind the reference from the --imu gyro "
                "(calib/time_offset.h) and score against the reference at t - lag; reports it");
  cmd->add_flag("--aligned", opt->aligned,
                "score aligned: remove the IMU's lag behind the reference (from the --imu gyro), "
                "then the constant earth- and sensor-frame rotations that best fit the estimate "
                "(eval/aligned_scoring.h); reports them. The as-given score is the default");
  cmd->add_flag("--json", opt->json, "print one JSON object instead of a table");
  AddStrictFlag(cmd, &opt->strict);
  cmd->callback([opt] { Run(*opt); });
}

const CommandRegistrar kRegistrar("score", &Register);

}  // namespace
}  // namespace mimu::apps
