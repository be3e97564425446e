// For every BROAD trial in eval::DefaultBroadDir() (skipped, saying so, when absent): calibrate
// the magnetometer from the trial itself (calib/mag_ellipsoid.h, --mag-fit auto unless given)
// and print the norm relative spread (std/mean of |m|) before and after, the fit type chosen,
// the direction coverage and the fraction of readings the robust loss down-weighted; a refusal
// is printed in place of the figures. Then the hard-iron segments (calib/hard_iron_segments.h,
// as `mimu calibrate --hard-iron-segments auto`, gyro bias from the static intervals or zero):
// their number (0: one hard iron, and why), the norm spread over all finite readings of the
// calibration applied with its segments (all%: the transients with the top-level hard iron),
// over the segments' readings only (in_seg%: without the transients) and the transients' total
// duration (s); with one hard iron both spreads are the single fit's over all readings.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>

#include "calib/gyro_bias.h"
#include "calib/hard_iron_segments.h"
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
  std::string only;
  app.add_option("--trial", only, "only the trials whose name contains this");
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
  std::printf("%-44s %-9s %8s %8s %8s %7s %8s | %4s %8s %8s %7s  %s\n", "trial", "fit", "before%",
              "after%", "coverage", "down%", "dip_deg", "segs", "all%", "in_seg%", "trans_s",
              "segments / why");
  for (const std::string& path : mimu::eval::ListBroadTrials(dir)) {
    if (!only.empty() && path.find(only) == std::string::npos) continue;
    const mimu::io::BroadTrial trial = mimu::io::ReadBroadMat(path);
    std::optional<mimu::calib::MagFit> single;
    std::string line;
    char buf[512];
    try {
      single = mimu::calib::FitMagnetometer(trial.imu, type, params);
      const mimu::calib::MagFit& f = *single;
      std::snprintf(buf, sizeof(buf), "%-44s %-9s %8.3f %8.3f %8.3f %7.2f %8.2f",
                    trial.name.c_str(), mimu::calib::MagFitTypeName(f.type),
                    100 * f.norm_spread_before, 100 * f.norm_spread_after, f.coverage,
                    100 * f.downweighted_fraction, f.dip_deg);
      line = buf;
    } catch (const mimu::Error& e) {
      line = trial.name + std::string(44 - std::min<size_t>(44, trial.name.size()), ' ') +
             " refused: " + e.what() + "\n" + std::string(88, ' ');
    }
    mimu::Vec3 bias = mimu::Vec3::Zero();
    try {
      bias = mimu::calib::EstimateGyroBias(trial.imu).bias;
    } catch (const mimu::Error&) {
      // No static interval: the raw gyro (the detection's lag keeps a bias's effect small).
    }
    try {
      const mimu::calib::HardIronSegmentation h = mimu::calib::FitHardIronSegments(
          trial.imu, bias, mimu::Mat3::Identity(), single ? &*single : nullptr, type, params);
      mimu::Calibration c;
      const mimu::calib::MagFit* m = h.used ? &h.shared : (single ? &*single : nullptr);
      double spread = std::nan("");
      if (m != nullptr) {
        c.mag_hard_iron = m->hard_iron;
        c.mag_soft_iron = m->soft_iron;
        c.q_imu_mag = m->q_imu_mag;
        if (h.used) {
          for (const auto& s : h.segments)
            c.mag_hard_iron_segments.push_back({s.t_start_s, s.t_end_s, s.hard_iron});
        }
        const mimu::ImuLog cal = c.Apply(trial.imu);
        double sum = 0.0, sum2 = 0.0;
        int n = 0;
        for (int i = 0; i < cal.size(); ++i) {
          if (!cal.mag.row(i).allFinite()) continue;
          const double v = cal.mag.row(i).norm();
          sum += v;
          sum2 += v * v;
          ++n;
        }
        const double mean = sum / n;
        spread = std::sqrt(std::max(0.0, sum2 / n - mean * mean) * n / (n - 1)) / mean;
      }
      std::string what;
      if (h.used) {
        for (const auto& s : h.segments) {
          std::snprintf(buf, sizeof(buf), "[%.1f-%.1f s %s %.2f->%.2f%%] ", s.t_start_s, s.t_end_s,
                        s.method.c_str(), 100 * s.norm_spread_before, 100 * s.norm_spread_after);
          what += buf;
        }
      } else {
        what = h.why;
      }
      double transient_s = 0.0;
      for (const auto& t : h.transients) transient_s += t.second - t.first;
      std::printf("%s | %4zu %8.3f %8.3f %7.1f  %s\n", line.c_str(), h.used ? h.segments.size() : 0,
                  100 * spread, h.used ? 100 * h.norm_spread_segmented : 100 * spread,
                  h.used ? transient_s : 0.0, what.c_str());
    } catch (const mimu::Error& e) {
      std::printf("%s | refused: %s\n", line.c_str(), e.what());
    }
  }
  return 0;
}
