// `mimu filter`: runs one online orientation filter over an IMU log (CSV or BROAD .mat) and
// writes the trajectory (q_ES per sample, gyro bias, mag_rejected / acc_rejected flags).
#include "filters/filter.h"

#include <iostream>
#include <memory>
#include <string>

#include "apps/commands.h"
#include "core/error.h"
#include "core/io/broad_mat.h"
#include "core/io/csv.h"
#include "core/io/json_io.h"
#include "eval/filter_config.h"

namespace mimu::apps {
namespace {

struct FilterOptions {
  std::string method;
  std::string input;
  std::string calibration;
  std::string params;
  std::string out;
  std::string gaps = "warn";  ///< --gaps: warn | refuse | split (apps/commands.h)
  bool strict = false;        ///< --strict: plausibility findings are errors
};

void Run(const FilterOptions& opt) {
  ImuLog log = ReadImuChecked(opt.input, opt.strict);
  nlohmann::json params = nlohmann::json::object();
  if (!opt.params.empty()) params = io::ReadJsonFile(opt.params);
  if (!params.is_object()) throw Error(opt.params + ": filter params must be a JSON object");
  if (!opt.calibration.empty()) {
    const Calibration calib =
        io::CalibrationFromJson(io::ReadJsonFile(opt.calibration), opt.calibration);
    log = calib.Apply(log);
    // A calibration that knows the local field supplies the filters' reference (unless the
    // params set it): the magnitude that defines a.u., and the dip when it is known.
    if (calib.field_magnitude > 0.0) {
      nlohmann::json& ref = params["mag_reference"];
      if (!ref.is_object()) ref = nlohmann::json::object();
      if (!ref.contains("field_magnitude")) ref["field_magnitude"] = calib.field_magnitude;
      if (!ref.contains("dip_deg") && calib.dip_deg != 0.0) ref["dip_deg"] = calib.dip_deg;
    }
  }
  // The params' errors name the --params file (the reader's own label names only the filter).
  const filters::FilterConfig config = [&] {
    try {
      return eval::FilterConfigFromJson(opt.method, params);
    } catch (const Error& e) {
      if (opt.params.empty()) throw;
      throw Error(opt.params + ": " + e.what());
    }
  }();
  // Under --gaps split the filter restarts after each gap, as on a log of its own.
  std::vector<Trajectory> parts;
  for (const LogSegment& s : SegmentsForGaps(log, opt.gaps, opt.input, 2)) {
    parts.push_back(filters::RunFilter(config, SliceImuLog(log, s.begin, s.end)));
  }
  const Trajectory traj = parts.size() == 1 ? parts[0] : ConcatTrajectories(parts);
  if (parts.size() > 1) {
    std::cout << opt.method << ": --gaps split: " << parts.size() << " stretches filtered apart\n";
  }
  io::WriteTrajectoryCsv(opt.out, traj);
  const VecX& rejected = *traj.extra.Find("mag_rejected");
  std::cout << opt.method << ": " << traj.size() << " samples, magnetometer rejected in "
            << static_cast<int>(rejected.sum()) << ", final gyro bias [deg/s] "
            << (traj.gyr_bias.row(traj.size() - 1) * kRadToDeg) << "\nwrote " << opt.out << "\n";
}

void Register(CLI::App& app) {
  auto opt = std::make_shared<FilterOptions>();
  CLI::App* cmd = app.add_subcommand(
      "filter", "Run an online orientation filter (gda, iecf, iecf6, dlkf, ekf, mahony) on a log");
  cmd->add_option("--method", opt->method, "filter method")
      ->required()
      ->check(CLI::IsMember(filters::FilterMethodNames(filters::FilterMethods())));
  cmd->add_option("--input", opt->input, "IMU log: imu.csv or a BROAD trial .mat")->required();
  cmd->add_option("--calibration", opt->calibration,
                  "calibration JSON applied to the raw log first");
  cmd->add_option("--params", opt->params,
                  "filter params JSON (keys per filter; \"preset\" picks a named default set)");
  cmd->add_option("--out", opt->out, "output trajectory CSV")->required();
  AddGapsOption(cmd, &opt->gaps);
  AddStrictFlag(cmd, &opt->strict);
  cmd->callback([opt] { Run(*opt); });
}

const CommandRegistrar kRegistrar("filter", &Register);

}  // namespace
}  // namespace mimu::apps
