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
         "\nInitial-rest diagnostic (not a score): mean earth-frame error rotation, deg, over the "
         "reference samples before the movement phase\n" +
         RestTable(rows);
}

}  // namespace mimu::eval
