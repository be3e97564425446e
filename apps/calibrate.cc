// `mimu calibrate`: calibration from a log (calib/calibrate.h): magnetometer hard/soft iron, its
// rotation to the IMU and the dip, accelerometer bias and scale from static poses, gyroscope
// bias from static intervals. Writes calib.json whole or not at all (no file on a refusal).
#include "calib/calibrate.h"

#include <iostream>
#include <memory>
#include <string>

#include "apps/commands.h"
#include "core/error.h"
#include "core/io/broad_mat.h"
#include "core/io/json_io.h"
#include "core/params_json.h"
#include "eval/calibration_json.h"

namespace mimu::apps {
namespace {

struct CalibrateCliOptions {
  std::string input;
  std::string out;
  std::string params;
  std::string mag_fit = "auto";
  std::string hard_iron_segments = "auto";
  bool no_gyro = false;
  bool no_mag = false;
  bool no_acc = false;
  bool gyro_scale = false;
  bool strict = false;  ///< --strict: plausibility findings are errors
};

void Run(const CalibrateCliOptions& o) {
  RefuseOverwritingInput(o.input, o.out);
  if (!o.params.empty()) RefuseOverwritingInput(o.params, o.out);
  calib::CalibrateParams params;
  if (!o.params.empty()) {
    params = io::ParamsFromJson<calib::CalibrateParams>(io::ReadJsonFile(o.params),
                                                        o.params + ": calibrate params");
  }
  calib::CalibrateOptions opt;
  for (const auto& c : calib::MagFitTypeChoices()) {
    if (o.mag_fit == c.first) opt.mag_fit = c.second;
  }
  for (const auto& c : calib::HardIronSegmentsModeChoices()) {
    if (o.hard_iron_segments == c.first) opt.hard_iron_segments = c.second;
  }
  opt.gyroscope = !o.no_gyro;
  opt.magnetometer = !o.no_mag;
  opt.accelerometer = !o.no_acc;
  opt.gyro_scale = o.gyro_scale;
  const ImuLog raw = ReadImuChecked(o.input, o.strict);
  // A refusal is about the log: its file first.
  const calib::CalibrationResult r = [&] {
    try {
      return calib::CalibrateFromLog(raw, opt, params);
    } catch (const Error& e) {
      throw Error(o.input + ": " + e.what());
    }
  }();
  io::WriteJsonFile(o.out, eval::CalibrationResultToJson(r, params, o.input));
  std::cout << o.input << ": " << raw.size() << " samples\n"
            << eval::CalibrationSummary(r) << "wrote " << o.out << "\n";
}

void Register(CLI::App& app) {
  auto o = std::make_shared<CalibrateCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "Calibrate magnetometer (hard/soft iron, rotation, dip), accelerometer and "
      "gyro bias from a log");
  cmd->add_option("--input", o->input, "IMU log: imu.csv or a BROAD trial .mat")->required();
  cmd->add_option("--out", o->out, "calibration JSON to write")->required();
  std::vector<std::string> names;
  for (const auto& c : calib::MagFitTypeChoices()) names.push_back(c.first);
  cmd->add_option("--mag-fit", o->mag_fit,
                  "magnetometer fit type (auto: the richest the data determine)")
      ->check(CLI::IsMember(names))
      ->default_val("auto");
  std::vector<std::string> seg_names;
  for (const auto& c : calib::HardIronSegmentsModeChoices()) seg_names.push_back(c.first);
  cmd->add_option("--hard-iron-segments", o->hard_iron_segments,
                  "a hard iron per time segment where the log shows it changing (a magnet "
                  "attached for a while): auto (only on evidence) or off")
      ->check(CLI::IsMember(seg_names))
      ->default_val("auto");
  cmd->add_flag("--no-gyro", o->no_gyro, "do not estimate the gyroscope bias");
  cmd->add_flag("--no-mag", o->no_mag, "do not calibrate the magnetometer");
  cmd->add_flag("--gyro-scale", o->gyro_scale,
                "also estimate the gyro scale and misalignment from the rotations between static "
                "poses");
  cmd->add_flag("--no-acc", o->no_acc, "do not estimate the accelerometer bias and scale");
  cmd->add_option("--params", o->params,
                  "calibration params JSON (keys of calib::CalibrateParams, read strictly)");
  AddStrictFlag(cmd, &o->strict);
  cmd->callback([o] { Run(*o); });
}

const CommandRegistrar kRegistrar("calibrate", &Register);

}  // namespace
}  // namespace mimu::apps
