// Why no rule on the log alone switches a joint hard iron on for BROAD's phone trial (27) and
// off for the fast-translation trials (16, 18): per trial, what the log says about a constant
// hard iron b, and what b does to the as-given score.
//
// Evidence: the least squares m_k = R_kᵀ h_E + b (calib/mag_sphere.h FitHardIronWithOrientation)
// over the knots the default smoother kept (every 11th sample, magnetometer read at its
// estimated latency), once with the smoother's orientation (what a log-only rule can see) and
// once with the optical reference (the best a log-only rule could see); printed: b, its
// standard error, the fit's conditioning, the residual rms with b and with b = 0, and the
// estimates from each half of the log. Effect: the smoother's as-given total RMSE with its
// defaults and with b (from the optical fit) removed from the readings as a calibration.
//
//   hard_iron_evidence [--trials SUBSTRING]
//
// On the 14 trials in ../shared/broad the fit is as well determined and as consistent between
// halves on 16 and 18 as on 27, yet removing it helps 27 and hurts 16 and 18 (docs/tuning.md).
// BROAD: Laidig, Caruso, Cereatti, Seel, Data 6(7):72, 2021, CC BY 4.0.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "calib/mag_sphere.h"
#include "core/error.h"
#include "core/io/broad_mat.h"
#include "eval/broad_runner.h"
#include "eval/data_paths.h"
#include "smoother/mag_delay.h"
#include "smoother/smoother.h"

namespace {

using namespace mimu;

/// Every this many samples one pair enters the fits (the smoother's knot interval on BROAD).
constexpr int kStride = 11;

void PrintFit(const char* orientation, const std::vector<Quat>& q, const std::vector<Vec3>& m) {
  const size_t h = q.size() / 2;
  const calib::OrientedHardIronFit all = calib::FitHardIronWithOrientation(q, m);
  const calib::OrientedHardIronFit a = calib::FitHardIronWithOrientation(
      std::vector<Quat>(q.begin(), q.begin() + h), std::vector<Vec3>(m.begin(), m.begin() + h));
  const calib::OrientedHardIronFit b = calib::FitHardIronWithOrientation(
      std::vector<Quat>(q.begin() + h, q.end()), std::vector<Vec3>(m.begin() + h, m.end()));
  // Residual rms with b = 0: h_E is then the mean earth-frame reading.
  Vec3 mean = Vec3::Zero();
  for (size_t i = 0; i < q.size(); ++i) mean += q[i] * m[i];
  mean /= static_cast<double>(q.size());
  double ss = 0.0;
  for (size_t i = 0; i < q.size(); ++i) ss += (q[i] * m[i] - mean).squaredNorm();
  auto v = [](const Vec3& x) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "[%5.2f %5.2f %5.2f]", x.x(), x.y(), x.z());
    return std::string(buf);
  };
  auto half = [&](const calib::OrientedHardIronFit& f) {
    return f.ok ? v(f.hard_iron) : std::string("  (not determined)  ");
  };
  std::printf("  %-9s b %s se %s cond %.1e rms %.3f (b = 0: %.3f) halves %s %s\n", orientation,
              all.ok ? v(all.hard_iron).c_str() : "(not determined)   ",
              v(all.hard_iron_std).c_str(), all.conditioning, all.rms_residual,
              std::sqrt(ss / q.size()), half(a).c_str(), half(b).c_str());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("hard-iron evidence and effect per BROAD trial");
  std::string filter;
  app.add_option("--trials", filter, "only trials whose file name contains this");
  CLI11_PARSE(app, argc, argv);
  try {
    std::printf("magnetometer units: uT; b from the fit of m = R^T h_E + b over the kept knots\n");
    for (const std::string& path : eval::ListBroadTrials(eval::DefaultBroadDir())) {
      if (std::filesystem::path(path).filename().string().find(filter) == std::string::npos) {
        continue;
      }
      const io::BroadTrial trial = io::ReadBroadMat(path);
      const smoother::SmootherResult r = smoother::Smooth(trial.imu);
      const VecX& bad = *r.trajectory.extra.Find("mag_disturbed");
      const MatX3 mag = smoother::ShiftMagnetometer(trial.imu, r.summary.mag_delay_s);
      std::vector<Quat> qs, qr;
      std::vector<Vec3> ms, mr;
      for (int k = 0; k < trial.imu.size(); k += kStride) {
        if (bad[k] != 0.0) continue;
        const Vec3 m = mag.row(k).transpose();
        qs.push_back(r.trajectory.q(k));
        ms.push_back(m);
        if (trial.reference.q_wxyz.row(k).hasNaN()) continue;
        qr.push_back(trial.reference.q(k));
        mr.push_back(m);
      }
      const calib::OrientedHardIronFit ref = calib::FitHardIronWithOrientation(qr, mr);
      ImuLog corrected = trial.imu;
      if (ref.ok) corrected.mag.rowwise() -= ref.hard_iron.transpose();
      const double plain = eval::ScoreBroadTrial(trial, r.trajectory).all.total_deg;
      const double fitted =
          ref.ok
              ? eval::ScoreBroadTrial(trial, smoother::Smooth(corrected).trajectory).all.total_deg
              : NAN;
      std::printf("%s: total RMSE as given %.2f deg, with the optical fit's b removed %.2f deg\n",
                  trial.name.c_str(), plain, fitted);
      PrintFit("smoother", qs, ms);
      PrintFit("optical", qr, mr);
    }
  } catch (const Error& e) {
    std::cerr << "hard_iron_evidence: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
