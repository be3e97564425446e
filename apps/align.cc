// `mimu align`: IMU <-> motion-capture alignment (calib/alignment.h): the marker cluster's
// rotation to the IMU, the time offset (and clock drift) between the recordings, the gyro bias,
// the mocap world's rotation to ENU, and the mocap reference as q_earth_imu on the IMU
// timestamps. Writes nothing on a refusal; each output is written whole or not at all.
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "apps/commands.h"
#include "calib/alignment.h"
#include "core/error.h"
#include "core/io/broad_mat.h"
#include "core/io/csv.h"
#include "core/io/json_io.h"
#include "core/params_json.h"
#include "eval/alignment_json.h"

namespace mimu::apps {
namespace {

struct AlignCliOptions {
  std::string imu, mocap, out, reference, calibration, params;
  std::vector<std::string> world;  // source [TRAJ.csv]
  std::string trajectory;
  std::string orientation_from;
  bool estimate_drift = false;
  double time_offset_guess_s = 0.0;
  bool guess_given = false;
  bool strict = false;  ///< --strict: plausibility findings are errors
};

void Run(const AlignCliOptions& o) {
  for (const std::string& out : {o.out, o.reference}) {
    if (out.empty()) continue;
    for (const std::string& in : {o.imu, o.mocap, o.calibration, o.params, o.trajectory}) {
      if (!in.empty()) RefuseOverwritingInput(in, out);
    }
  }
  calib::AlignmentParams params;
  if (!o.params.empty()) {
    params = io::ParamsFromJson<calib::AlignmentParams>(io::ReadJsonFile(o.params),
                                                        o.params + ": align params");
  }
  if (o.estimate_drift) params.body.estimate_drift = true;
  if (o.guess_given) params.body.time_offset_guess_s = o.time_offset_guess_s;
  if (!o.orientation_from.empty()) {
    for (const auto& c : calib::OrientationSourceChoices())
      if (o.orientation_from == c.first) params.orientation_from = c.second;
  }
  std::string trajectory = o.trajectory;
  if (!o.world.empty()) {
    bool known = false;
    for (const auto& c : calib::WorldSourceChoices()) {
      if (o.world[0] == c.first) params.world_source = c.second, known = true;
    }
    if (!known)
      throw Error("--world must be from-imu, from-trajectory or none, got '" + o.world[0] + "'");
    if (o.world.size() > 1) trajectory = o.world[1];
  }
  Trajectory traj;
  if (params.world_source == calib::WorldSource::kFromTrajectory) {
    if (trajectory.empty()) {
      throw Error("--world from-trajectory needs a trajectory: --world from-trajectory TRAJ.csv");
    }
    traj = io::ReadTrajectoryCsv(trajectory);
    CheckCsvEnd(trajectory, traj.size(), o.strict);
  }
  ImuLog imu = ReadImuChecked(o.imu, o.strict);
  if (!o.calibration.empty()) {
    imu = io::CalibrationFromJson(io::ReadJsonFile(o.calibration), o.calibration).Apply(imu);
  }
  const MocapLog mocap = io::ReadMocapCsv(o.mocap);
  CheckCsvEnd(o.mocap, mocap.size(), o.strict);
  const calib::AlignmentResult r = calib::AlignMocap(
      imu, mocap, params,
      params.world_source == calib::WorldSource::kFromTrajectory ? &traj : nullptr);
  if (!o.reference.empty()) io::WriteTrajectoryCsv(o.reference, r.reference);
  io::WriteJsonFile(o.out, eval::AlignmentResultToJson(r, params, o.imu, o.mocap));
  std::cout << o.imu << ": " << imu.size() << " samples; " << o.mocap << ": " << mocap.size()
            << " frames (" << (r.from_markers ? "orientation from markers" : "quaternions") << ")\n"
            << eval::AlignmentSummary(r) << "wrote " << o.out;
  if (!o.reference.empty()) std::cout << " and " << o.reference;
  std::cout << "\n";
}

void Register(CLI::App& app) {
  auto o = std::make_shared<AlignCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "align",
      "Align a mocap log to the IMU: marker-to-IMU rotation, time offset and drift, gyro bias, "
      "mocap world to ENU; the reference on the IMU timestamps");
  cmd->add_option("--imu", o->imu, "IMU log: imu.csv or a BROAD trial .mat")->required();
  cmd->add_option("--mocap", o->mocap,
                  "mocap log CSV (t on the mocap clock; qw..qz and/or marker columns m0_x...; "
                  "NaN rows are gaps; any rate)")
      ->required();
  cmd->add_option("--out", o->out, "alignment JSON to write")->required();
  cmd->add_option("--reference", o->reference,
                  "also write the mocap reference as q_earth_imu on the IMU timestamps (trajectory "
                  "CSV for mimu score; gaps NaN)");
  cmd->add_flag("--estimate-drift", o->estimate_drift,
                "also estimate a linear clock drift: t_mocap = (1 + drift) t_imu + offset");
  cmd->add_option("--world", o->world,
                  "mocap world to ENU: from-imu (accelerometer tilt, magnetometer heading; "
                  "default), from-trajectory TRAJ.csv (a q_earth_imu trajectory on the IMU "
                  "timestamps, e.g. mimu smooth's), or none")
      ->expected(1, 2);
  cmd->add_option("--orientation-from", o->orientation_from,
                  "cluster orientation from the log's quaternions or a fit of its markers "
                  "(default auto: quaternions when present)")
      ->check(CLI::IsMember({"auto", "quaternions", "markers"}));
  cmd->add_option("--time-offset-guess", o->time_offset_guess_s,
                  "centre of the time-offset search, s (t_mocap − t_imu; default 0, searched "
                  "within ±body.max_offset_s = 30 s)")
      ->each([o](const std::string&) { o->guess_given = true; });
  cmd->add_option("--calibration", o->calibration, "calibration JSON applied to the IMU log first");
  cmd->add_option("--params", o->params,
                  "alignment params JSON (keys of calib::AlignmentParams, read strictly; "
                  "mimu params align lists them)");
  AddStrictFlag(cmd, &o->strict);
  cmd->callback([o] { Run(*o); });
}

const CommandRegistrar kRegistrar("align", &Register);

}  // namespace
}  // namespace mimu::apps
