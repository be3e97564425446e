// The smoother on every BROAD trial of a directory, beside offline VQF: total / heading /
// inclination RMSE (deg; movement phase, estimates as given, no time shift; eval/metrics) per
// trial and mean, the difference to VQF, and the smoothing time per trial (median of --runs
// runs, default 3). Prints issue 5's acceptance figures: mean total <= 1.3 deg, mean
// inclination <= 0.45 deg, no trial worse than VQF's total + 0.3 deg.
//
//   broad_smoother [--trials SUBSTRING] [--params SMOOTHER.json] [--runs N] [--hard-iron]
//                  [--diagnostics] [--json OUT]
//
// --diagnostics adds three tables that are not scores:
//  - timing: the RMSE with the estimate read 1 sample early (q_{k-1} against reference k) and
//    1 sample late (q_{k+1}); it shows how much of the remaining error is a sub-sample timing
//    offset between the IMU and the optical reference, which the toolkit's time convention
//    (q_k after gyro sample k, as BROAD and VQF) keeps;
//  - IMU lag: the lag of the IMU behind the reference over the movement phase, from the gyro
//    against the reference's angular velocity (calib/time_offset.h); the "lag floor", the RMSE
//    of the reference against itself delayed by that lag (what a perfect estimator on the IMU's
//    time base would score from the lag alone); and the smoother's RMSE with its estimate read
//    that lag later (slerp); and that estimate once more with the constant earth-frame and
//    sensor-frame rotations that best explain its error removed (least squares over the
//    movement phase): a residual misalignment of the reference (optical world against gravity,
//    marker cluster against the IMU's axes) is invisible to any estimator that sees only the
//    IMU, so what remains after both is the part an estimator could still reduce;
//  - initial rest: the mean earth-frame error rotation (east, north, up components of
//    2·vec(q_est ⊗ q_ref*)) over the reference samples before the movement phase, and the
//    heading error that the north tilt component alone would cause through the magnetometer
//    (−tan(dip) · north): a heading offset at rest that the tilt does not explain is a
//    difference between the magnetometer's north and the reference's.
// --hard-iron additionally smooths 33_disturbed_attached_magnet_2cm (issue 5's hard-iron trial)
// and 27_disturbed_phone_vibration_B (a phone on the sensor: a hard iron) with the joint hard-iron
// estimate off and on (estimate_hard_iron), and, as a check of the premise rather than a
// method, with the hard iron fitted against the reference orientation over the samples the
// smoother kept, applied as a calibration (estimate off).
// --json OUT writes every figure, per trial, with the diagnostics under "diagnostics" when
// --diagnostics is given.
//
// The directory is $MIMU_BROAD_DIR, else the compile-time MIMU_DEFAULT_BROAD_DIR.
// BROAD: Laidig, Caruso, Cereatti, Seel, Data 6(7):72, 2021, CC BY 4.0.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "calib/mag_sphere.h"
#include "calib/time_offset.h"
#include "core/error.h"
#include "core/io/broad_mat.h"
#include "core/io/json_io.h"
#include "core/params_json.h"
#include "core/signal.h"
#include "eval/broad_runner.h"
#include "eval/metrics.h"
#include "eval/tables.h"
#include "smoother/mag_delay.h"
#include "smoother/smoother.h"

namespace {

using mimu::eval::FormatNumber;

/// Offline VQF (Laidig & Seel 2023, its C++ implementation, default parameters, 9-axis) on
/// these files, scored with BROAD's metrics: the table of ../shared/broad/README.md
/// ("Reference figures on these files"), degrees.
struct VqfFigures {
  double total, heading, inclination;
};
const std::map<std::string, VqfFigures>& OfflineVqf() {
  static const std::map<std::string, VqfFigures> table = {
      {"02_undisturbed_slow_rotation_B", {1.01, 0.97, 0.31}},
      {"05_undisturbed_slow_rotation_with_breaks_B", {0.63, 0.57, 0.27}},
      {"07_undisturbed_fast_rotation_B", {1.71, 1.42, 0.96}},
      {"09_undisturbed_fast_rotation_with_breaks_B", {1.52, 1.26, 0.84}},
      {"11_undisturbed_slow_translation_B", {0.61, 0.55, 0.26}},
      {"14_undisturbed_slow_translation_with_breaks_B", {0.36, 0.27, 0.24}},
      {"16_undisturbed_fast_translation_B", {0.58, 0.39, 0.43}},
      {"18_undisturbed_fast_translation_with_breaks_B", {0.68, 0.41, 0.54}},
      {"25_disturbed_tapping_B", {1.24, 1.22, 0.27}},
      {"27_disturbed_phone_vibration_B", {6.41, 6.40, 0.28}},
      {"29_disturbed_stationary_magnet_B", {1.81, 1.60, 0.85}},
      {"31_disturbed_stationary_magnet_D", {3.98, 3.87, 0.92}},
      {"33_disturbed_attached_magnet_2cm", {1.81, 1.77, 0.39}},
      {"35_disturbed_attached_magnet_4cm", {1.41, 1.34, 0.43}},
  };
  return table;
}
/// The README's mean row (over the 14 trials).
constexpr VqfFigures kOfflineVqfMean = {1.70, 1.57, 0.50};

// Issue 5's targets on these 14 trials.
constexpr double kTargetMeanTotalDeg = 1.3;
constexpr double kTargetMeanInclinationDeg = 0.45;
constexpr double kTargetMarginOverVqfDeg = 0.3;

/// --hard-iron: issue 5's trial, and the phone trial, whose sensor-frame offset is a hard iron.
const std::vector<std::string> kHardIronTrials = {"33_disturbed_attached_magnet_2cm",
                                                  "27_disturbed_phone_vibration_B"};
constexpr int kDeg = 2;

struct TrialRun {
  mimu::eval::OrientationMetrics metrics;
  mimu::smoother::SmootherSummary summary;
  double median_runtime_s = 0.0;
  mimu::VecX mag_disturbed;  ///< the trajectory's flag (first run)
};

/// The estimate read `shift` samples off: sample k carries q_{k+shift} (clamped at the ends).
mimu::Trajectory Shifted(const mimu::Trajectory& tr, int shift) {
  mimu::Trajectory out = tr;
  const int n = tr.size();
  for (int k = 0; k < n; ++k) out.q_wxyz.row(k) = tr.q_wxyz.row(std::clamp(k + shift, 0, n - 1));
  return out;
}

/// Diagnostics of one smoothed trial (--diagnostics).
struct Diagnostics {
  mimu::eval::RmseSet early, late;                 ///< estimate read one sample early / late
  mimu::Vec3 rest_error_deg = mimu::Vec3::Zero();  ///< east, north, up at the initial rest
  int rest_samples = 0;
  mimu::calib::TimeOffsetEstimate lag;  ///< IMU behind the reference, movement phase
  mimu::eval::RmseSet lag_floor;        ///< reference against itself delayed by the lag
  mimu::eval::RmseSet at_lag;           ///< estimate read the lag later
  /// ...and with a constant earth-frame and a constant sensor-frame rotation removed (fitted
  /// against the reference over the movement phase): what neither the lag nor a fixed
  /// misalignment of the reference (optical world vs gravity, marker cluster vs IMU axes),
  /// both invisible to an estimator that sees only the IMU, explains.
  mimu::eval::RmseSet at_lag_aligned;
  mimu::Vec3 earth_deg = mimu::Vec3::Zero(), sensor_deg = mimu::Vec3::Zero();
};

/// The trajectory read `shift_s` later: sample k carries the orientation at t_k + shift_s
/// (slerp; NaN beyond the ends, which the scoring skips).
mimu::Trajectory ReadLater(const mimu::Trajectory& tr, double shift_s) {
  const mimu::VecX t = tr.t.array() + shift_s;
  mimu::Trajectory out = mimu::ResampleOrientation(tr, t);
  out.t = tr.t;
  return out;
}

/// The estimate with the constant rotations that best explain its error removed:
/// q_ref ≈ Exp(ε) ⊗ q_est ⊗ Exp(δ) over the samples where `mask` is set, so that
/// Log(q_ref ⊗ q_est⁻¹) ≈ ε + R(q_est) δ, linear least squares in (ε, δ) iterated to
/// convergence (Gauss-Newton, small angles). Returns the corrected estimate; ε, δ in *earth,
/// *sensor (rad).
mimu::Trajectory WithoutConstantMisalignment(const mimu::Trajectory& est,
                                             const mimu::Trajectory& ref, const mimu::VecX& mask,
                                             mimu::Vec3* earth, mimu::Vec3* sensor) {
  mimu::Quat qe = mimu::Quat::Identity(), qs = mimu::Quat::Identity();
  mimu::Trajectory out = est;
  for (int iter = 0; iter < 5; ++iter) {
    Eigen::Matrix<double, 6, 6> AtA = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> Atb = Eigen::Matrix<double, 6, 1>::Zero();
    for (int k = 0; k < est.size(); ++k) {
      if (mask[k] < 0.5 || ref.q_wxyz.row(k).hasNaN() || out.q_wxyz.row(k).hasNaN()) continue;
      Eigen::Matrix<double, 3, 6> A;
      A << mimu::Mat3::Identity(), mimu::QuatToMatrix(out.q(k));
      const mimu::Vec3 e = mimu::QuatLog(ref.q(k) * out.q(k).conjugate());
      AtA += A.transpose() * A;
      Atb += A.transpose() * e;
    }
    const Eigen::Matrix<double, 6, 1> x = AtA.ldlt().solve(Atb);
    qe = (mimu::QuatExp(x.head<3>()) * qe).normalized();
    qs = (qs * mimu::QuatExp(x.tail<3>())).normalized();
    for (int k = 0; k < est.size(); ++k) {
      if (!est.q_wxyz.row(k).hasNaN()) out.set_q(k, (qe * est.q(k) * qs).normalized());
    }
    if (x.norm() < 1e-10) break;
  }
  *earth = mimu::QuatLog(qe);
  *sensor = mimu::QuatLog(qs);
  return out;
}

Diagnostics Diagnose(const mimu::io::BroadTrial& trial, const mimu::Trajectory& est) {
  Diagnostics d;
  d.early = mimu::eval::ScoreBroadTrial(trial, Shifted(est, -1)).all;
  d.late = mimu::eval::ScoreBroadTrial(trial, Shifted(est, 1)).all;
  const mimu::VecX movement = mimu::eval::MovementMask(trial.reference, trial.name);
  for (int k = 0; k < est.size() && movement[k] < 0.5; ++k) {
    if (trial.reference.q_wxyz.row(k).hasNaN()) continue;
    mimu::Quat e = est.q(k) * trial.reference.q(k).conjugate();
    if (e.w() < 0.0) e.coeffs() = -e.coeffs();
    d.rest_error_deg += 2.0 * e.vec() * mimu::kRadToDeg;
    ++d.rest_samples;
  }
  if (d.rest_samples > 0) d.rest_error_deg /= d.rest_samples;
  d.lag = mimu::calib::EstimateTimeOffset(trial.imu, trial.reference, movement);
  if (d.lag.estimated) {
    d.lag_floor =
        mimu::eval::ScoreBroadTrial(trial, ReadLater(trial.reference, -d.lag.offset_s)).all;
    const mimu::Trajectory later = ReadLater(est, d.lag.offset_s);
    d.at_lag = mimu::eval::ScoreBroadTrial(trial, later).all;
    mimu::Vec3 earth, sensor;
    d.at_lag_aligned =
        mimu::eval::ScoreBroadTrial(
            trial, WithoutConstantMisalignment(later, trial.reference, movement, &earth, &sensor))
            .all;
    d.earth_deg = earth * mimu::kRadToDeg;
    d.sensor_deg = sensor * mimu::kRadToDeg;
  }
  return d;
}

TrialRun SmoothTrial(const mimu::io::BroadTrial& trial,
                     const mimu::smoother::SmootherParams& params, int runs,
                     Diagnostics* diag = nullptr) {
  TrialRun r;
  std::vector<double> times;
  for (int i = 0; i < runs; ++i) {
    const auto start = std::chrono::steady_clock::now();
    const mimu::smoother::SmootherResult res = mimu::smoother::Smooth(trial.imu, params);
    times.push_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    if (i == 0) {
      r.metrics = mimu::eval::ScoreBroadTrial(trial, res.trajectory);
      r.summary = res.summary;
      r.mag_disturbed = *res.trajectory.extra.Find("mag_disturbed");
      if (diag != nullptr) *diag = Diagnose(trial, res.trajectory);
    }
  }
  r.median_runtime_s = mimu::Median(times);
  return r;
}

std::string Signed(double v) { return (v > 0 ? "+" : "") + FormatNumber(v, kDeg); }

int Run(int argc, char** argv) {
  std::string trial_filter, params_path, json_out;
  int runs = 3;
  bool hard_iron = false, diagnostics = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--trials" && i + 1 < argc) {
      trial_filter = argv[++i];
    } else if (arg == "--params" && i + 1 < argc) {
      params_path = argv[++i];
    } else if (arg == "--runs" && i + 1 < argc) {
      runs = std::atoi(argv[++i]);
    } else if (arg == "--hard-iron") {
      hard_iron = true;
    } else if (arg == "--diagnostics") {
      diagnostics = true;
    } else if (arg == "--json" && i + 1 < argc) {
      json_out = argv[++i];
    } else {
      std::cerr << "usage: broad_smoother [--trials SUBSTRING] [--params SMOOTHER.json] "
                   "[--runs N] [--hard-iron] [--diagnostics] [--json OUT]\n";
      return 2;
    }
  }
  if (runs < 1) throw mimu::Error("--runs must be >= 1");
  const mimu::smoother::SmootherParams params =
      params_path.empty() ? mimu::smoother::SmootherParams()
                          : mimu::io::ParamsFromJson<mimu::smoother::SmootherParams>(
                                mimu::io::ReadJsonFile(params_path), params_path + ": smoother params");
  const char* env = std::getenv("MIMU_BROAD_DIR");
  const std::string dir = env && *env ? env : MIMU_DEFAULT_BROAD_DIR;

  std::cout << "Smoother on BROAD (" << dir << "): RMSE in deg over movement == 1, as given; "
            << "runtime = median of " << runs << " run(s), wall clock, num_threads "
            << params.solver.num_threads << "\n"
            << "Offline VQF: ../shared/broad/README.md 'Reference figures on these files' "
               "(Laidig & Seel 2023 C++ implementation, default parameters, 9-axis)\n"
            << "BROAD: Laidig, Caruso, Cereatti, Seel, Data 6(7):72, 2021, CC BY 4.0\n\n";
  mimu::eval::TextTable t({"trial", "total", "heading", "incl.", "VQF total", "heading", "incl.",
                           "d total", "d heading", "d incl.", "samples", "runtime [s]"});
  std::vector<mimu::eval::OrientationMetrics> all;
  nlohmann::json jtrials = nlohmann::json::array();
  double vqf_sum[3] = {0, 0, 0};
  int vqf_count = 0;
  std::vector<std::string> worse_than_vqf;
  double total_runtime = 0.0;
  mimu::eval::TextTable tt(
      {"trial", "total q_{k-1}", "q_k", "q_{k+1}", "incl. q_{k-1}", "q_k", "q_{k+1}"});
  double shift_sum[2][3] = {{0, 0, 0}, {0, 0, 0}};  // [total, incl.] x [k-1, k, k+1]
  mimu::eval::TextTable rt(
      {"trial", "east", "north", "up = heading", "-tan(dip) north", "rest samples"});
  mimu::Vec3 rest_sum = mimu::Vec3::Zero();
  int rest_trials = 0;
  mimu::eval::TextTable lt({"trial", "IMU lag [samples]", "[ms]", "lag floor total", "incl.",
                            "read at lag: total", "incl.", "+ aligned: total", "incl.",
                            "earth tilt", "sensor rot."});
  constexpr int kLagCols = 10;
  double lag_sum[kLagCols] = {};
  int lag_trials = 0;
  for (const std::string& path : mimu::eval::ListBroadTrials(dir)) {
    if (!trial_filter.empty() && path.find(trial_filter) == std::string::npos) continue;
    const mimu::io::BroadTrial trial = mimu::io::ReadBroadMat(path);
    Diagnostics dg;
    const TrialRun r = SmoothTrial(trial, params, runs, diagnostics ? &dg : nullptr);
    total_runtime += r.median_runtime_s;
    all.push_back(r.metrics);
    const mimu::eval::RmseSet& s = r.metrics.all;
    if (diagnostics) {
      const mimu::eval::RmseSet* cols[3] = {&dg.early, &s, &dg.late};
      std::vector<std::string> trow = {trial.name};
      for (int c = 0; c < 3; ++c) trow.push_back(FormatNumber(cols[c]->total_deg, kDeg));
      for (int c = 0; c < 3; ++c) trow.push_back(FormatNumber(cols[c]->inclination_deg, kDeg));
      for (int c = 0; c < 3; ++c) {
        shift_sum[0][c] += cols[c]->total_deg;
        shift_sum[1][c] += cols[c]->inclination_deg;
      }
      tt.AddRow(trow);
      const mimu::Vec3& e = dg.rest_error_deg;
      const double tilt_heading = -std::tan(r.summary.dip_deg * mimu::kDegToRad) * e.y();
      rt.AddRow({trial.name, FormatNumber(e.x(), kDeg), FormatNumber(e.y(), kDeg),
                 FormatNumber(e.z(), kDeg), FormatNumber(tilt_heading, kDeg),
                 std::to_string(dg.rest_samples)});
      if (dg.rest_samples > 0) {
        rest_sum += e;
        ++rest_trials;
      }
      if (dg.lag.estimated) {
        const double v[kLagCols] = {
            dg.lag.offset_samples,         dg.lag.offset_s * 1e3,
            dg.lag_floor.total_deg,        dg.lag_floor.inclination_deg,
            dg.at_lag.total_deg,           dg.at_lag.inclination_deg,
            dg.at_lag_aligned.total_deg,   dg.at_lag_aligned.inclination_deg,
            dg.earth_deg.head<2>().norm(), dg.sensor_deg.norm()};
        std::vector<std::string> lrow = {trial.name};
        for (int c = 0; c < kLagCols; ++c) {
          lrow.push_back(FormatNumber(v[c], kDeg));
          lag_sum[c] += v[c];
        }
        lt.AddRow(lrow);
        ++lag_trials;
      } else {
        std::vector<std::string> lrow(kLagCols + 1, "-");
        lrow[0] = trial.name;
        lt.AddRow(lrow);
      }
    }
    std::vector<std::string> row = {trial.name, FormatNumber(s.total_deg, kDeg),
                                    FormatNumber(s.heading_deg, kDeg),
                                    FormatNumber(s.inclination_deg, kDeg)};
    nlohmann::json j = r.metrics.ToJson();
    j["trial"] = trial.name;
    j["samples"] = trial.imu.size();
    j["median_runtime_s"] = r.median_runtime_s;
    j["summary"] = mimu::io::WriteParams(r.summary);
    if (diagnostics) {
      auto rmse = [](const mimu::eval::RmseSet& x) {
        return nlohmann::json{{"total_deg", x.total_deg},
                              {"heading_deg", x.heading_deg},
                              {"inclination_deg", x.inclination_deg}};
      };
      nlohmann::json d = {{"read_one_early", rmse(dg.early)},
                          {"read_one_late", rmse(dg.late)},
                          {"rest_error_enu_deg",
                           {dg.rest_error_deg.x(), dg.rest_error_deg.y(), dg.rest_error_deg.z()}},
                          {"rest_samples", dg.rest_samples},
                          {"imu_lag_estimated", dg.lag.estimated}};
      if (dg.lag.estimated) {
        d["imu_lag_s"] = dg.lag.offset_s;
        d["imu_lag_samples"] = dg.lag.offset_samples;
        d["lag_floor"] = rmse(dg.lag_floor);
        d["read_at_lag"] = rmse(dg.at_lag);
        d["read_at_lag_aligned"] = rmse(dg.at_lag_aligned);
        d["aligned_earth_rotvec_deg"] = {dg.earth_deg.x(), dg.earth_deg.y(), dg.earth_deg.z()};
        d["aligned_sensor_rotvec_deg"] = {dg.sensor_deg.x(), dg.sensor_deg.y(), dg.sensor_deg.z()};
      }
      j["diagnostics"] = d;
    }
    auto it = OfflineVqf().find(trial.name);
    if (it != OfflineVqf().end()) {
      const VqfFigures& v = it->second;
      row.insert(row.end(),
                 {FormatNumber(v.total, kDeg), FormatNumber(v.heading, kDeg),
                  FormatNumber(v.inclination, kDeg), Signed(s.total_deg - v.total),
                  Signed(s.heading_deg - v.heading), Signed(s.inclination_deg - v.inclination)});
      vqf_sum[0] += v.total;
      vqf_sum[1] += v.heading;
      vqf_sum[2] += v.inclination;
      ++vqf_count;
      if (s.total_deg > v.total + kTargetMarginOverVqfDeg) worse_than_vqf.push_back(trial.name);
      j["vqf_offline"] = {
          {"total_deg", v.total}, {"heading_deg", v.heading}, {"inclination_deg", v.inclination}};
    } else {
      row.insert(row.end(), {"-", "-", "-", "-", "-", "-"});
    }
    row.push_back(std::to_string(trial.imu.size()));
    row.push_back(FormatNumber(r.median_runtime_s, 3));
    t.AddRow(row);
    jtrials.push_back(std::move(j));
  }
  if (all.empty()) throw mimu::Error(dir + ": no trial matches '" + trial_filter + "'");
  const mimu::eval::OrientationMetrics mean = mimu::eval::MeanOfTrials(all);
  t.AddSeparator();
  // The VQF mean of the trials run (equals the README's mean row when all 14 are run).
  const bool all_vqf = vqf_count == static_cast<int>(OfflineVqf().size()) &&
                       static_cast<int>(all.size()) == vqf_count;
  const VqfFigures vmean =
      all_vqf ? kOfflineVqfMean
              : VqfFigures{vqf_sum[0] / vqf_count, vqf_sum[1] / vqf_count, vqf_sum[2] / vqf_count};
  std::vector<std::string> mrow = {"mean", FormatNumber(mean.all.total_deg, kDeg),
                                   FormatNumber(mean.all.heading_deg, kDeg),
                                   FormatNumber(mean.all.inclination_deg, kDeg)};
  if (vqf_count > 0) {
    mrow.insert(mrow.end(),
                {FormatNumber(vmean.total, kDeg), FormatNumber(vmean.heading, kDeg),
                 FormatNumber(vmean.inclination, kDeg), Signed(mean.all.total_deg - vmean.total),
                 Signed(mean.all.heading_deg - vmean.heading),
                 Signed(mean.all.inclination_deg - vmean.inclination)});
  } else {
    mrow.insert(mrow.end(), {"-", "-", "-", "-", "-", "-"});
  }
  mrow.push_back("");
  mrow.push_back(FormatNumber(total_runtime / all.size(), 3));
  t.AddRow(mrow);
  std::cout << t.Format() << "\n";
  if (vqf_count < static_cast<int>(all.size())) {
    std::cout << "(VQF mean over the " << vqf_count << " trial(s) with a published figure)\n";
  }

  auto verdict = [](bool ok) { return ok ? "yes" : "NO"; };
  std::cout << "Issue 5 targets (set for the 14 trials of ../shared/broad; run here on "
            << all.size() << "):\n"
            << "  mean total <= " << kTargetMeanTotalDeg
            << " deg: " << FormatNumber(mean.all.total_deg, kDeg) << " -> "
            << verdict(mean.all.total_deg <= kTargetMeanTotalDeg) << "\n"
            << "  mean inclination <= " << kTargetMeanInclinationDeg
            << " deg: " << FormatNumber(mean.all.inclination_deg, kDeg) << " -> "
            << verdict(mean.all.inclination_deg <= kTargetMeanInclinationDeg) << "\n"
            << "  no trial worse than VQF total + " << kTargetMarginOverVqfDeg << " deg: ";
  if (worse_than_vqf.empty()) {
    std::cout << "yes\n";
  } else {
    std::cout << "NO (";
    for (size_t i = 0; i < worse_than_vqf.size(); ++i) {
      std::cout << (i ? ", " : "") << worse_than_vqf[i];
    }
    std::cout << ")\n";
  }

  if (diagnostics) {
    tt.AddSeparator();
    std::vector<std::string> trow = {"mean"};
    for (int m = 0; m < 2; ++m)
      for (int c = 0; c < 3; ++c) trow.push_back(FormatNumber(shift_sum[m][c] / all.size(), kDeg));
    tt.AddRow(trow);
    std::cout << "\nTiming diagnostic (not a score): RMSE with the estimate read one sample early "
                 "/ as given / one sample late against the same reference sample\n"
              << tt.Format();
    if (rest_trials > 0) {
      rest_sum /= rest_trials;
      rt.AddSeparator();
      rt.AddRow({"mean", FormatNumber(rest_sum.x(), kDeg), FormatNumber(rest_sum.y(), kDeg),
                 FormatNumber(rest_sum.z(), kDeg), "", ""});
    }
    if (lag_trials > 0) {
      lt.AddSeparator();
      std::vector<std::string> lrow = {"mean"};
      for (int c = 0; c < kLagCols; ++c) {
        lrow.push_back(FormatNumber(lag_sum[c] / lag_trials, kDeg));
      }
      lt.AddRow(lrow);
    }
    std::cout << "\nIMU lag diagnostic (not a score): the IMU behind the optical reference over "
                 "the movement phase (gyro against the reference's rate, calib/time_offset.h); "
                 "lag floor = RMSE of the reference delayed by that lag against itself; read at "
                 "lag = the smoother's RMSE with its estimate read that lag later; + aligned = "
                 "that estimate with the constant earth-frame and sensor-frame rotations that "
                 "best fit its error removed (earth tilt, sensor rot. = their angles, deg)\n"
              << lt.Format();
    std::cout << "\nInitial-rest diagnostic (not a score): mean earth-frame error rotation, deg, "
                 "over the reference samples before the movement phase\n"
              << rt.Format();
  }

  nlohmann::json jhard_all;
  for (const std::string& hard_iron_trial :
       hard_iron ? kHardIronTrials : std::vector<std::string>{}) {
    nlohmann::json jhard;
    const std::string path = dir + "/" + hard_iron_trial + ".mat";
    if (!std::filesystem::exists(path)) {
      std::cout << "\n--hard-iron: " << path << " not found, skipped\n";
      jhard_all[hard_iron_trial] = {{"skipped", "not found: " + path}};
      continue;
    }
    const mimu::io::BroadTrial trial = mimu::io::ReadBroadMat(path);
    mimu::eval::TextTable h(
        {"hard iron", "total", "heading", "incl.", "hard iron [uT]", "runtime [s]"});
    auto add_row = [&](const std::string& label, const std::string& key, const TrialRun& r,
                       const mimu::Vec3* b) {
      h.AddRow({label, FormatNumber(r.metrics.all.total_deg, kDeg),
                FormatNumber(r.metrics.all.heading_deg, kDeg),
                FormatNumber(r.metrics.all.inclination_deg, kDeg),
                b != nullptr ? "[" + FormatNumber(b->x(), 2) + ", " + FormatNumber(b->y(), 2) +
                                   ", " + FormatNumber(b->z(), 2) + "]"
                             : "-",
                FormatNumber(r.median_runtime_s, 3)});
      nlohmann::json j = r.metrics.ToJson();
      j["summary"] = mimu::io::WriteParams(r.summary);
      if (b != nullptr) j["hard_iron"] = {b->x(), b->y(), b->z()};
      jhard[key] = j;
    };
    mimu::smoother::SmootherParams p = params;
    p.magnetometer.hard_iron.policy = mimu::smoother::HardIronPolicy::kOff;
    const TrialRun off = SmoothTrial(trial, p, runs);
    add_row("joint estimate off", "off", off, nullptr);
    p.magnetometer.hard_iron.policy = mimu::smoother::HardIronPolicy::kEstimate;
    const TrialRun on = SmoothTrial(trial, p, runs);
    add_row("joint estimate on", "on", on, &on.summary.hard_iron);
    // Not a method, a check of the premise: the hard iron fitted against the REFERENCE
    // orientation (calib::FitHardIronWithOrientation) over the samples the smoother without it
    // kept, the magnetometer read at the smoother's latency estimate, then subtracted from the
    // log as a calibration and smoothed with the joint estimate off. If even this offset
    // scores worse than none, no hard-iron estimate from the log can win on this trial. (The
    // corrected log's run estimates its own latency, as any run of the smoother does.)
    const mimu::MatX3 mag = mimu::smoother::ShiftMagnetometer(trial.imu, off.summary.mag_delay_s);
    std::vector<mimu::Quat> q;
    std::vector<mimu::Vec3> m;
    for (int k = 0; k < trial.imu.size(); ++k) {
      if (off.mag_disturbed[k] != 0.0 || trial.reference.q_wxyz.row(k).hasNaN()) continue;
      q.push_back(trial.reference.q(k));
      m.push_back(mag.row(k).transpose());
    }
    const mimu::calib::OrientedHardIronFit fit = mimu::calib::FitHardIronWithOrientation(q, m);
    jhard["reference_fit_details"] = {
        {"ok", fit.ok},
        {"samples", fit.used},
        {"rms_residual", fit.rms_residual},
        {"conditioning", fit.conditioning},
        {"hard_iron", {fit.hard_iron.x(), fit.hard_iron.y(), fit.hard_iron.z()}},
        {"hard_iron_std", {fit.hard_iron_std.x(), fit.hard_iron_std.y(), fit.hard_iron_std.z()}}};
    if (fit.ok) {
      mimu::io::BroadTrial corrected = trial;
      corrected.imu.mag.rowwise() -= fit.hard_iron.transpose();
      p.magnetometer.hard_iron.policy = mimu::smoother::HardIronPolicy::kOff;
      const TrialRun oracle = SmoothTrial(corrected, p, runs);
      add_row("reference fit, as calibration", "reference_fit", oracle, &fit.hard_iron);
    }
    std::cout << "\n"
              << hard_iron_trial << ", smoother params as above (reference fit: " << fit.used
              << " samples the smoother kept, rms residual " << FormatNumber(fit.rms_residual, 2)
              << " uT" << (fit.ok ? "" : "; no fit: orientations too alike") << "):\n"
              << h.Format();
    if (hard_iron_trial == kHardIronTrials[0]) {
      std::cout << "Issue 5 target: with the joint hard iron, " << hard_iron_trial
                << " beats itself without it: " << FormatNumber(on.metrics.all.total_deg, kDeg)
                << " vs " << FormatNumber(off.metrics.all.total_deg, kDeg) << " deg total -> "
                << (on.metrics.all.total_deg < off.metrics.all.total_deg ? "yes" : "NO") << "\n";
    }
    jhard_all[hard_iron_trial] = jhard;
  }

  if (!json_out.empty()) {
    nlohmann::json j = {{"dir", dir},
                        {"params", mimu::io::WriteParams(params)},
                        {"trials", jtrials},
                        {"mean", mean.ToJson()},
                        {"vqf_offline_mean",
                         {{"total_deg", vmean.total},
                          {"heading_deg", vmean.heading},
                          {"inclination_deg", vmean.inclination}}}};
    if (hard_iron) j["hard_iron"] = jhard_all;
    mimu::io::WriteJsonFile(json_out, j);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "broad_smoother: error: " << e.what() << "\n";
    return 1;
  }
}
