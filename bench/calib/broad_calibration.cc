// For every BROAD trial in eval::DefaultBroadDir() (skipped, saying so, when absent): calibrate
// the magnetometer from the trial itself (calib/mag_ellipsoid.h, --mag-fit auto unless given)
// and print the norm relative spread (std/mean of |m|) before and after, the fit type chosen,
// the direction coverage and the fraction of readings the robust loss down-weighted; a refusal
// is printed in place of the figures.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>

#include "calib/mag_ellipsoid.h"
#include "core/error.h"
#include "core/io/broad_mat.h"
#include "core/io/json_io.h"
#include "core/params_json.h"
#include "eval/broad_runner.h"
#include "eval/data_paths.h"

int main(int argc, char** argv) {
  CLI::App app("Magnetometer norm spread before/after calibrating each BROAD trial from itself");
  std::string fit_name = "auto";
  std::string params_path;
  app.add_option("--mag-fit", fit_name, "identity, diagonal, symmetric, full or auto");
  app.add_option("--params", params_path,
                 "magnetometer fit params JSON (calib::MagFitParams keys, read strictly)");
  CLI11_PARSE(app, argc, argv);
  mimu::calib::MagFitType type = mimu::calib::MagFitType::kAuto;
  bool known = false;
  for (const auto& c : mimu::calib::MagFitTypeChoices()) {
    if (fit_name == c.first) {
      type = c.second;
      known = true;
    }
  }
  if (!known) {
    std::cerr << "unknown --mag-fit " << fit_name << "\n";
    return 1;
  }
  mimu::calib::MagFitParams params;
  try {
    if (!params_path.empty()) {
      params = mimu::io::ParamsFromJson<mimu::calib::MagFitParams>(
          mimu::io::ReadJsonFile(params_path), params_path);
    }
  } catch (const mimu::Error& e) {
    std::cerr << e.what() << "\n";
    return 1;
  }
  const std::string dir = mimu::eval::DefaultBroadDir();
  if (!std::filesystem::is_directory(dir)) {
    std::cout << "skipped: no BROAD directory " << dir << "\n";
    return 0;
  }
  std::printf("%-44s %-9s %8s %8s %8s %7s %8s\n", "trial", "fit", "before%", "after%", "coverage",
              "down%", "dip_deg");
  for (const std::string& path : mimu::eval::ListBroadTrials(dir)) {
    const mimu::io::BroadTrial trial = mimu::io::ReadBroadMat(path);
    try {
      const mimu::calib::MagFit f = mimu::calib::FitMagnetometer(trial.imu, type, params);
      std::printf("%-44s %-9s %8.3f %8.3f %8.3f %7.2f %8.2f\n", trial.name.c_str(),
                  mimu::calib::MagFitTypeName(f.type), 100 * f.norm_spread_before,
                  100 * f.norm_spread_after, f.coverage, 100 * f.downweighted_fraction, f.dip_deg);
    } catch (const mimu::Error& e) {
      std::printf("%-44s refused: %s\n", trial.name.c_str(), e.what());
    }
  }
  return 0;
}
