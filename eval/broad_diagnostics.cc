#include "eval/broad_diagnostics.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>

#include "core/conventions.h"
#include "core/signal.h"
#include "eval/broad_runner.h"
#include "eval/tables.h"
#include "smoother/mag_delay.h"

namespace mimu::eval {
namespace {

constexpr int kDeg = 2;  // decimals of the tables
// Columns of the lag table after the trial name.
constexpr int kLagCols = 10;

nlohmann::json RmseJson(const RmseSet& x) {
  return {{"total_deg", x.total_deg},
          {"heading_deg", x.heading_deg},
          {"inclination_deg", x.inclination_deg}};
}

nlohmann::json Vec3Json(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

// The mean earth-frame error rotation over the reference samples before the movement phase.
void InitialRestError(const Trajectory& est, const Trajectory& ref, const VecX& movement,
                      BroadDiagnostics* d) {
  for (int k = 0; k < est.size() && movement[k] < 0.5; ++k) {
    if (ref.q_wxyz.row(k).hasNaN()) continue;
    Quat e = est.q(k) * ref.q(k).conjugate();
    if (e.w() < 0.0) e.coeffs() = -e.coeffs();
    d->rest_error_deg += 2.0 * e.vec() * kRadToDeg;
    ++d->rest_samples;
  }
  if (d->rest_samples > 0) d->rest_error_deg /= d->rest_samples;
}

std::string TiltTable(const std::vector<BroadDiagnosticsRow>& rows) {
  TextTable tt({"trial", "aligned incl.", "tilt RMS", "slow (1 s mean)", "fast (rest)",
                "ref vs gyro: 1 sample", "10", "100"});
  constexpr int kCols = 7;
  double sum[kCols] = {};
  int trials = 0;
  for (const BroadDiagnosticsRow& r : rows) {
    const BroadDiagnostics& d = r.diagnostics;
    if (!d.lag.estimated) {
      std::vector<std::string> row(kCols + 1, "-");
      row[0] = r.trial;
      tt.AddRow(row);
      continue;
    }
    const double v[kCols] = {d.at_lag_aligned.inclination_deg,
                             d.tilt_rms_deg,
                             d.tilt_slow_rms_deg,
                             d.tilt_fast_rms_deg,
                             d.ref_gyro_deg[0],
                             d.ref_gyro_deg[1],
                             d.ref_gyro_deg[2]};
    std::vector<std::string> row = {r.trial};
    for (int c = 0; c < kCols; ++c) {
      row.push_back(FormatNumber(v[c], kDeg));
      sum[c] += v[c];
    }
    tt.AddRow(row);
    ++trials;
  }
  if (trials > 0) {
    tt.AddSeparator();
    std::vector<std::string> mean = {"mean"};
    for (double x : sum) mean.push_back(FormatNumber(x / trials, kDeg));
    tt.AddRow(mean);
  }
  return tt.Format();
}

std::string TimingTable(const std::vector<BroadDiagnosticsRow>& rows) {
  TextTable tt({"trial", "total q_{k-1}", "q_k", "q_{k+1}", "incl. q_{k-1}", "q_k", "q_{k+1}"});
  double sum[2][3] = {{0, 0, 0}, {0, 0, 0}};  // [total, incl.] x [k-1, k, k+1]
  for (const BroadDiagnosticsRow& r : rows) {
    const RmseSet* cols[3] = {&r.diagnostics.early, &r.as_given, &r.diagnostics.late};
    std::vector<std::string> row = {r.trial};
    for (int c = 0; c < 3; ++c) row.push_back(FormatNumber(cols[c]->total_deg, kDeg));
    for (int c = 0; c < 3; ++c) row.push_back(FormatNumber(cols[c]->inclination_deg, kDeg));
    for (int c = 0; c < 3; ++c) {
      sum[0][c] += cols[c]->total_deg;
      sum[1][c] += cols[c]->inclination_deg;
    }
    tt.AddRow(row);
  }
  tt.AddSeparator();
  std::vector<std::string> mean = {"mean"};
  for (int m = 0; m < 2; ++m) {
    for (int c = 0; c < 3; ++c) mean.push_back(FormatNumber(sum[m][c] / rows.size(), kDeg));
  }
  tt.AddRow(mean);
  return tt.Format();
}

std::string LagTable(const std::vector<BroadDiagnosticsRow>& rows) {
  TextTable lt({"trial", "IMU lag [samples]", "[ms]", "lag floor total", "incl.",
                "read at lag: total", "incl.", "+ aligned: total", "incl.", "earth tilt",
                "sensor rot."});
  double sum[kLagCols] = {};
  int trials = 0;
  for (const BroadDiagnosticsRow& r : rows) {
    const BroadDiagnostics& d = r.diagnostics;
    std::vector<std::string> row(kLagCols + 1, "-");
    row[0] = r.trial;
    if (d.lag.estimated) {
      const double v[kLagCols] = {d.lag.offset_samples,         d.lag.offset_s * 1e3,
                                  d.lag_floor.total_deg,        d.lag_floor.inclination_deg,
                                  d.at_lag.total_deg,           d.at_lag.inclination_deg,
                                  d.at_lag_aligned.total_deg,   d.at_lag_aligned.inclination_deg,
                                  d.earth_deg.head<2>().norm(), d.sensor_deg.norm()};
      for (int c = 0; c < kLagCols; ++c) {
        row[c + 1] = FormatNumber(v[c], kDeg);
        sum[c] += v[c];
      }
      ++trials;
    }
    lt.AddRow(row);
  }
  if (trials > 0) {
    lt.AddSeparator();
    std::vector<std::string> mean = {"mean"};
    for (int c = 0; c < kLagCols; ++c) mean.push_back(FormatNumber(sum[c] / trials, kDeg));
    lt.AddRow(mean);
  }
  return lt.Format();
}

std::string RestTable(const std::vector<BroadDiagnosticsRow>& rows) {
  TextTable rt({"trial", "east", "north", "up = heading", "-tan(dip) north", "rest samples"});
  Vec3 sum = Vec3::Zero();
  int trials = 0;
  for (const BroadDiagnosticsRow& r : rows) {
    const Vec3& e = r.diagnostics.rest_error_deg;
    // The heading error the north tilt alone would cause through the magnetometer.
    const double tilt_heading = -std::tan(r.dip_deg * kDegToRad) * e.y();
    rt.AddRow({r.trial, FormatNumber(e.x(), kDeg), FormatNumber(e.y(), kDeg),
               FormatNumber(e.z(), kDeg), FormatNumber(tilt_heading, kDeg),
               std::to_string(r.diagnostics.rest_samples)});
    if (r.diagnostics.rest_samples > 0) {
      sum += e;
      ++trials;
    }
  }
  if (trials > 0) {
    sum /= trials;
    rt.AddSeparator();
    rt.AddRow({"mean", FormatNumber(sum.x(), kDeg), FormatNumber(sum.y(), kDeg),
               FormatNumber(sum.z(), kDeg), "", ""});
  }
  return rt.Format();
}

}  // namespace

TiltScales TiltByTimeScale(const Trajectory& est, const Trajectory& ref, const VecX& mask,
                           double window_s) {
  CHECK_EQ(est.size(), ref.size());
  CHECK_EQ(mask.size(), est.size());
  const int n = est.size();
  std::vector<Eigen::Vector2d> tilt(n, Eigen::Vector2d::Zero());
  std::vector<char> ok(n, 0);
  for (int k = 0; k < n; ++k) {
    if (mask[k] == 0.0 || ref.q_wxyz.row(k).hasNaN() || est.q_wxyz.row(k).hasNaN()) continue;
    Quat e = est.q(k) * ref.q(k).conjugate();
    if (e.w() < 0.0) e.coeffs() = -e.coeffs();
    tilt[k] = 2.0 * e.vec().head<2>() * kRadToDeg;
    ok[k] = 1;
  }
  // The window's sum and count move with two indices over the sorted timestamps.
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  int count = 0, lo = 0, hi = 0;
  double all2 = 0.0, slow2 = 0.0, fast2 = 0.0;
  TiltScales r;
  const double half = 0.5 * window_s;
  for (int k = 0; k < n; ++k) {
    for (; hi < n && est.t[hi] <= est.t[k] + half; ++hi) {
      if (ok[hi]) sum += tilt[hi], ++count;
    }
    for (; est.t[lo] < est.t[k] - half; ++lo) {
      if (ok[lo]) sum -= tilt[lo], --count;
    }
    if (!ok[k]) continue;
    const Eigen::Vector2d slow = sum / count;
    all2 += tilt[k].squaredNorm();
    slow2 += slow.squaredNorm();
    fast2 += (tilt[k] - slow).squaredNorm();
    ++r.samples;
  }
  if (r.samples == 0) return r;
  r.all_deg = std::sqrt(all2 / r.samples);
  r.slow_deg = std::sqrt(slow2 / r.samples);
  r.fast_deg = std::sqrt(fast2 / r.samples);
  return r;
}

double ReferenceGyroDisagreement(const ImuLog& imu, const Trajectory& ref, const VecX& mask,
                                 const MatX3& bias, const Vec3& sensor_rotvec, int m) {
  CHECK_EQ(ref.size(), imu.size());
  CHECK_EQ(mask.size(), imu.size());
  CHECK_GE(m, 1);
  const int n = imu.size();
  const bool with_bias = bias.rows() == n;
  const Quat D = QuatExp(sensor_rotvec);
  // run[k]: how many consecutive samples up to k are in the mask with a finite reference;
  // g[k]: the gyro integrated from sample 0, so that the gyro's rotation from k to k + m is
  // g[k]* ⊗ g[k+m].
  std::vector<int> run(n, 0);
  std::vector<Quat> g(n, Quat::Identity());
  for (int k = 0; k < n; ++k) {
    const bool usable = mask[k] != 0.0 && !ref.q_wxyz.row(k).hasNaN();
    run[k] = usable ? (k > 0 ? run[k - 1] : 0) + 1 : 0;
    if (k == 0) continue;
    Vec3 w = imu.gyr.row(k).transpose();
    if (with_bias) w -= bias.row(k).transpose();
    g[k] = IntegrateGyroStep(g[k - 1], w, imu.t[k] - imu.t[k - 1]);
  }
  double sum2 = 0.0;
  int count = 0;
  for (int k = 0; k + m < n; ++k) {
    if (run[k + m] < m + 1) continue;
    const Quat d_gyr = g[k].conjugate() * g[k + m];
    const Quat d_ref = D * ref.q(k).conjugate() * ref.q(k + m) * D.conjugate();
    sum2 += QuatLog(d_gyr.conjugate() * d_ref).squaredNorm();
    ++count;
  }
  return count > 0 ? std::sqrt(sum2 / count) * kRadToDeg : 0.0;
}

Trajectory ShiftedBySamples(const Trajectory& tr, int shift) {
  Trajectory out = tr;
  const int n = tr.size();
  for (int k = 0; k < n; ++k) out.q_wxyz.row(k) = tr.q_wxyz.row(std::clamp(k + shift, 0, n - 1));
  return out;
}

Trajectory ReadLater(const Trajectory& tr, double shift_s) {
  const VecX t = tr.t.array() + shift_s;
  Trajectory out = ResampleOrientation(tr, t);
  out.t = tr.t;
  return out;
}

BroadDiagnostics DiagnoseBroadTrial(const io::BroadTrial& trial, const Trajectory& est) {
  BroadDiagnostics d;
  d.early = ScoreBroadTrial(trial, ShiftedBySamples(est, -1)).all;
  d.late = ScoreBroadTrial(trial, ShiftedBySamples(est, 1)).all;
  const VecX movement = MovementMask(trial.reference, trial.name);
  InitialRestError(est, trial.reference, movement, &d);
  d.lag = calib::EstimateTimeOffset(trial.imu, trial.reference, movement);
  if (d.lag.estimated) {
    d.lag_floor = ScoreBroadTrial(trial, ReadLater(trial.reference, -d.lag.offset_s)).all;
    const Trajectory later = ReadLater(est, d.lag.offset_s);
    d.at_lag = ScoreBroadTrial(trial, later).all;
    const calib::ConstantRotations m =
        calib::FitConstantRotations(later, trial.reference, movement);
    d.at_lag_aligned = ScoreBroadTrial(trial, m.corrected).all;
    const TiltScales tilt = TiltByTimeScale(m.corrected, trial.reference, movement);
    d.tilt_rms_deg = tilt.all_deg;
    d.tilt_slow_rms_deg = tilt.slow_deg;
    d.tilt_fast_rms_deg = tilt.fast_deg;
    const Trajectory ref_at_lag = ReadLater(trial.reference, -d.lag.offset_s);
    for (int i = 0; i < 3; ++i) {
      d.ref_gyro_deg[i] = ReferenceGyroDisagreement(trial.imu, ref_at_lag, movement, est.gyr_bias,
                                                    m.sensor_rotvec, kIncrementSamples[i]);
    }
    d.earth_deg = m.earth_rotvec * kRadToDeg;
    d.sensor_deg = m.sensor_rotvec * kRadToDeg;
  }
  return d;
}

calib::OrientedHardIronFit FitHardIronToReference(const io::BroadTrial& trial, double mag_delay_s,
                                                  const VecX& exclude) {
  CHECK_EQ(exclude.size(), trial.imu.size());
  const MatX3 mag = smoother::ShiftMagnetometer(trial.imu, mag_delay_s);
  std::vector<Quat> q;
  std::vector<Vec3> m;
  for (int k = 0; k < trial.imu.size(); ++k) {
    if (exclude[k] != 0.0 || trial.reference.q_wxyz.row(k).hasNaN()) continue;
    q.push_back(trial.reference.q(k));
    m.push_back(mag.row(k).transpose());
  }
  return calib::FitHardIronWithOrientation(q, m);
}

nlohmann::json BroadDiagnostics::ToJson() const {
  nlohmann::json d = {{"read_one_early", RmseJson(early)},
                      {"read_one_late", RmseJson(late)},
                      {"rest_error_enu_deg", Vec3Json(rest_error_deg)},
                      {"rest_samples", rest_samples},
                      {"imu_lag_estimated", lag.estimated}};
  if (lag.estimated) {
    d["imu_lag_s"] = lag.offset_s;
    d["imu_lag_samples"] = lag.offset_samples;
    d["lag_floor"] = RmseJson(lag_floor);
    d["read_at_lag"] = RmseJson(at_lag);
    d["read_at_lag_aligned"] = RmseJson(at_lag_aligned);
    d["aligned_earth_rotvec_deg"] = Vec3Json(earth_deg);
    d["aligned_sensor_rotvec_deg"] = Vec3Json(sensor_deg);
    d["aligned_tilt_rms_deg"] = {{"all", tilt_rms_deg},
                                 {"slow", tilt_slow_rms_deg},
                                 {"fast", tilt_fast_rms_deg},
                                 {"window_s", kTiltSplitWindowS}};
    nlohmann::json inc = nlohmann::json::object();
    for (int i = 0; i < 3; ++i) inc[std::to_string(kIncrementSamples[i])] = ref_gyro_deg[i];
    d["reference_gyro_disagreement_deg"] = inc;
  }
  return d;
}

std::string FormatBroadDiagnostics(const std::vector<BroadDiagnosticsRow>& rows) {
  return "\nTiming diagnostic (not a score): RMSE with the estimate read one sample early / as "
         "given / one sample late against the same reference sample\n" +
         TimingTable(rows) +
         "\nIMU lag diagnostic (not a score): the IMU behind the optical reference over the "
         "movement phase (gyro against the reference's rate, calib/time_offset.h); lag floor = "
         "RMSE of the reference delayed by that lag against itself; read at lag = the smoother's "
         "RMSE with its estimate read that lag later; + aligned = that estimate with the "
         "constant earth-frame and sensor-frame rotations that best fit its error removed "
         "(earth tilt, sensor rot. = their angles, deg)\n" +
         LagTable(rows) +
         "\nAligned tilt by time scale (not a score): the + aligned estimate's tilt error (east, "
         "north of its earth-frame error rotation), RMS over the movement phase, whole, its "
         "centred 1 s moving average, and the rest; over a second the gyro integrates "
         "orientation to hundredths of a degree, so the fast part is reference jitter or tilt "
         "the gyro did not see; ref vs gyro = RMS angle between the reference's own rotation "
         "over 1, 10, 100 samples (read at the lag, in the IMU's axes) and the gyro's (bias "
         "removed), deg: what does not grow with the interval is the reference's jitter\n" +
         TiltTable(rows) +
         "\nInitial-rest diagnostic (not a score): mean earth-frame error rotation, deg, over the "
         "reference samples before the movement phase\n" +
         RestTable(rows);
}

}  // namespace mimu::eval
