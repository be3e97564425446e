// `mimu convert`: a BROAD trial (.mat) to the toolkit's CSV files.
#include <filesystem>
#include <iostream>
#include <string>

#include "apps/commands.h"
#include "core/error.h"
#include "core/io/broad_mat.h"
#include "core/io/csv.h"

namespace mimu::apps {
namespace {

struct ConvertOptions {
  std::string input;
  std::string out_dir;
  int first_sample = 0;
  int num_samples = 0;  // 0 = to the end
};

void Run(const ConvertOptions& opt) {
  if (!io::IsMatFile(opt.input)) {
    throw Error(opt.input + ": convert expects a BROAD .mat file");
  }
  io::BroadTrial trial = io::ReadBroadMat(opt.input);
  if (opt.first_sample != 0 || opt.num_samples != 0) {
    const int count = opt.num_samples > 0 ? opt.num_samples : trial.imu.size() - opt.first_sample;
    trial = io::SliceBroadTrial(trial, opt.first_sample, count);
  }
  io::CreateOutputDirectories(opt.out_dir);
  const std::string imu_path = (std::filesystem::path(opt.out_dir) / "imu.csv").string();
  const std::string ref_path = (std::filesystem::path(opt.out_dir) / "reference.csv").string();
  io::WriteImuCsv(imu_path, trial.imu);
  io::WriteTrajectoryCsv(ref_path, trial.reference);
  const VecX& movement = *trial.reference.extra.Find("movement");
  const int gaps = static_cast<int>(trial.reference.q_wxyz.col(0).array().isNaN().count());
  std::cout << trial.name << ": " << trial.imu.size() << " samples at " << trial.sampling_rate_hz
            << " Hz, " << static_cast<int>(movement.sum()) << " in the movement phase, " << gaps
            << " without optical reference\n"
            << "wrote " << imu_path << "\nwrote " << ref_path << "\n";
}

void Register(CLI::App& app) {
  auto opt = std::make_shared<ConvertOptions>();
  CLI::App* cmd = app.add_subcommand(
      "convert", "Convert a BROAD trial (.mat) to DIR/imu.csv and DIR/reference.csv");
  cmd->add_option("--input", opt->input, "BROAD trial file (.mat)")->required();
  cmd->add_option("--out-dir", opt->out_dir, "output directory (created if missing)")->required();
  cmd->add_option("--first-sample", opt->first_sample,
                  "first sample to convert (excerpts keep the original t_k = k / rate)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--num-samples", opt->num_samples, "number of samples to convert (0 = all)")
      ->check(CLI::NonNegativeNumber);
  cmd->callback([opt] { Run(*opt); });
}

const CommandRegistrar kRegistrar("convert", &Register);

}  // namespace
}  // namespace mimu::apps
