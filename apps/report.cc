// `mimu report`: one self-contained HTML page for one smoothed log (eval/evaluation_report.h):
// Euler angles, gyro bias, field magnitude and dip with the smoother's rejected stretches
// shaded, the disturbance and rest flags, the covariance's 1-sigma bands and the summary.
#include "eval/report.h"

#include <iostream>
#include <memory>
#include <string>

#include "apps/commands.h"
#include "core/io/csv.h"
#include "core/io/json_io.h"
#include "eval/evaluation_report.h"

namespace mimu::apps {
namespace {

struct ReportOptions {
  std::string trajectory, imu, calibration, summary, covariance, out;
  bool strict = false;
};

void Run(const ReportOptions& o) {
  RefuseOverwritingInput(o.trajectory, o.out);
  RefuseOverwritingInput(o.imu, o.out);
  ImuLog imu = ReadImuChecked(o.imu, o.strict);
  if (!o.calibration.empty()) {
    imu = io::CalibrationFromJson(io::ReadJsonFile(o.calibration), o.calibration).Apply(imu);
  }
  const Trajectory tr = io::ReadTrajectoryCsv(o.trajectory);
  CheckCsvEnd(o.trajectory, tr.size(), o.strict);
  const nlohmann::json summary = o.summary.empty() ? nlohmann::json() : io::ReadJsonFile(o.summary);
  std::unique_ptr<io::CsvTable> cov;
  if (!o.covariance.empty()) {
    cov = std::make_unique<io::CsvTable>(io::ReadCsv(o.covariance));
    CheckCsvEnd(o.covariance, cov->rows(), o.strict);
  }
  std::vector<eval::report::Section> sections;
  try {
    sections = eval::TrajectoryReportSections(tr, imu, summary, cov.get());
  } catch (const Error& e) {
    throw Error(o.trajectory + ": " + e.what());
  }
  eval::report::WriteReport(o.out, "mimukit: " + o.trajectory,
                            "trajectory " + o.trajectory + ", IMU log " + o.imu +
                                (o.calibration.empty() ? "" : ", calibration " + o.calibration),
                            sections);
  std::cout << "report: " << o.out << "\n";
}

void Register(CLI::App& app) {
  auto o = std::make_shared<ReportOptions>();
  CLI::App* cmd = app.add_subcommand(
      "report", "HTML page with plots of one smoothed log (trajectory, bias, field, flags)");
  cmd->add_option("--trajectory", o->trajectory, "trajectory CSV (mimu smooth --out)")->required();
  cmd->add_option("--imu", o->imu, "the IMU log it was computed from (.csv or BROAD .mat)")
      ->required();
  cmd->add_option("--calibration", o->calibration,
                  "calibration JSON applied to the log first (as given to mimu smooth)");
  cmd->add_option("--summary", o->summary, "summary JSON (mimu smooth --summary)");
  cmd->add_option("--covariance", o->covariance, "knot covariance CSV (mimu smooth --covariance)");
  cmd->add_option("--out", o->out, "output HTML page")->required();
  AddStrictFlag(cmd, &o->strict);
  cmd->callback([o] { Run(*o); });
}

const CommandRegistrar kRegistrar("report", &Register);

}  // namespace
}  // namespace mimu::apps
