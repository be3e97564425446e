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
  eval::ScoreRequest q;
  q.estimate = io::ReadTrajectoryCsv(opt.estimate);
  CheckCsvEnd(opt.estimate, q.estimate.size(), opt.strict);
  q.reference = io::ReadTrajectoryCsv(opt.reference);
  CheckCsvEnd(opt.reference, q.reference.size(), opt.strict);
  ImuLog imu;
  if (!opt.imu.empty()) {
    imu = ReadImuChecked(opt.imu, opt.strict);
    q.imu = &imu;
  }
  q.estimate_name = opt.estimate;
  q.reference_name = opt.reference;
  q.imu_name = opt.imu;
  q.mask = opt.mask;
  q.remove_heading_offset = opt.remove_heading_offset;
  q.remove_time_offset = opt.remove_time_offset;
  q.aligned = opt.aligned;
  const eval::OrientationMetrics m = eval::ScoreEstimate(q);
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
