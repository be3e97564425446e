// `mimu apply-calibration`: applies a calibration JSON (data/README.md) to a raw IMU log and
// writes the calibrated log as imu.csv (atomically).
#include <iostream>
#include <memory>
#include <string>

#include "apps/commands.h"
#include "core/io/broad_mat.h"
#include "core/io/csv.h"
#include "core/io/json_io.h"

namespace mimu::apps {
namespace {

struct ApplyOptions {
  std::string input;
  std::string calibration;
  std::string out;
  bool strict = false;  ///< --strict: plausibility findings are errors
};

void Run(const ApplyOptions& o) {
  RefuseOverwritingInput(o.input, o.out);
  RefuseOverwritingInput(o.calibration, o.out);
  const ImuLog raw = ReadImuChecked(o.input, o.strict);
  const Calibration c = io::CalibrationFromJson(io::ReadJsonFile(o.calibration), o.calibration);
  io::WriteImuCsv(o.out, c.Apply(raw));
  std::cout << "applied " << o.calibration << " to " << raw.size() << " samples of " << o.input
            << "\nwrote " << o.out << "\n";
}

void Register(CLI::App& app) {
  auto o = std::make_shared<ApplyOptions>();
  CLI::App* cmd =
      app.add_subcommand("apply-calibration", "Apply a calibration JSON to a raw IMU log");
  cmd->add_option("--input", o->input, "IMU log: imu.csv or a BROAD trial .mat")->required();
  cmd->add_option("--calibration", o->calibration, "calibration JSON")->required();
  cmd->add_option("--out", o->out, "calibrated imu.csv to write")->required();
  AddStrictFlag(cmd, &o->strict);
  cmd->callback([o] { Run(*o); });
}

const CommandRegistrar kRegistrar("apply-calibration", &Register);

}  // namespace
}  // namespace mimu::apps
