// Smooth(): the stages of smoother/stages.h in order.
#include "smoother/smoother.h"

#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include "calib/mag_ellipsoid.h"
#include "core/error.h"
#include "smoother/stages.h"

namespace mimu::smoother {

/// Fewer samples than this cannot make two knots and a solve.
constexpr int kMinSamples = 10;

namespace {

/// Adds the wall time since the last call (or construction) to a stage's total, s.
class StageClock {
 public:
  StageClock() : last_(std::chrono::steady_clock::now()) {}
  void Add(double* stage_s) {
    const auto now = std::chrono::steady_clock::now();
    *stage_s += std::chrono::duration<double>(now - last_).count();
    last_ = now;
  }

 private:
  std::chrono::steady_clock::time_point last_;
};

/// The stages of stages.h in order, on a log whose magnetometer is used as given; adds each
/// stage's wall time to *times.
SmootherResult SmoothAsGiven(const ImuLog& log_in, const SmootherParams& p, StageTimes* times) {
  StageClock clock;
  internal::Context c(p);
  internal::PrepareMagnetometer(log_in, &c);
  clock.Add(&times->prepare_magnetometer);
  internal::Discretise(&c);
  internal::Initialise(&c);
  clock.Add(&times->initialise);
  c.rest = internal::DetectRest(*c.log, p.rest);
  clock.Add(&times->rest);
  internal::PreintegrateAll(&c);
  clock.Add(&times->preintegration);
  internal::InitMagnetometer(&c);
  clock.Add(&times->init_magnetometer);
  for (int it = 0; it < p.solver.outer_iterations; ++it) {
    if (it > 0) {
      internal::PreintegrateAll(&c);  // relinearise the gyro at the current bias
      clock.Add(&times->preintegration);
    }
    internal::OwnedProblem problem = internal::NewProblem();
    internal::BuildProblem(&c, problem.get());
    clock.Add(&times->build_problem);
    internal::SolveProblem(it, &c, problem.get());
    clock.Add(&times->solve);
    problem.reset();  // its cost and loss functions, counted with the building
    clock.Add(&times->build_problem);
    if (!c.last.IsSolutionUsable()) break;
    if (it + 1 < p.solver.outer_iterations) {
      internal::DetectDisturbances(it, &c);
      clock.Add(&times->detect_disturbances);
    }
  }
  SmootherResult result = internal::MakeResult(&c);
  clock.Add(&times->result);
  return result;
}

/// `p` with the accelerometer bias estimated as the self-calibration asks for an uncalibrated
/// log (unless the caller set its prior).
SmootherParams WithAccBias(const SmootherParams& p) {
  SmootherParams q = p;
  if (!q.accelerometer.bias_prior_sigma) {
    q.accelerometer.bias_prior_sigma = p.magnetometer.self_calibration.acc_bias_prior_sigma;
  }
  return q;
}

/// The self-calibration (smoother/self_calibration.h): fills `report` and returns the log
/// corrected as it decided (the gyro scale, then the magnetometer when the log looks
/// uncalibrated and the fit is not refused), or nothing when it kept the readings.
std::optional<ImuLog> SelfCalibrate(const ImuLog& log_in, const SmootherParams& p,
                                    SelfCalibrationReport* report) {
  const MagnetometerParams& m = p.magnetometer;
  if (m.self_calibration.mode == SelfCalibrationMode::kOff) return std::nullopt;
  // The gyro scale first: the 6-axis pass below integrates the gyro.
  std::optional<ImuLog> scaled;
  if (const std::optional<Mat3> S =
          DecideGyroScale(log_in, m.self_calibration.gyro_scale, &report->gyro_scale)) {
    scaled = log_in;
    scaled->gyr = log_in.gyr * S->transpose();  // rows: ω_cal = S ω
  }
  const ImuLog& log = scaled ? *scaled : log_in;
  if (m.mode == MagMode::kOff || !log.has_mag()) return scaled;
  if (!LooksUncalibrated(log, m.self_calibration, report)) return scaled;
  // The tilt at every sample from a 6-axis pass: the heading-only magnetometer of the final
  // solve does not move roll and pitch, so its tilt is this one too.
  SmootherParams six = WithAccBias(p);
  six.magnetometer.mode = MagMode::kOff;
  six.compute_covariance = false;
  StageTimes six_times;
  const Trajectory tilt = SmoothAsGiven(log, six, &six_times).trajectory;
  std::vector<Vec3> up(log.size());
  for (int k = 0; k < log.size(); ++k) up[k] = tilt.q(k).conjugate() * Vec3::UnitZ();
  calib::MagFit fit;
  try {
    fit = calib::FitMagnetometerWithUp(log, up, calib::MagFitType::kAuto, m.self_calibration.fit);
  } catch (const Error& e) {
    report->decision = "refused";
    report->reason = e.what();
    return scaled;
  }
  report->decision = "applied";
  report->acc_bias_estimated = six.accelerometer.bias_prior_sigma.has_value();
  report->reason =
      "an ellipsoid fitted on half of the log explains the other half's magnitude "
      "spread";
  report->fit_type = calib::MagFitTypeName(fit.type);
  report->hard_iron = fit.hard_iron;
  report->soft_iron = fit.soft_iron;
  report->q_imu_mag = fit.q_imu_mag;
  report->field_magnitude = fit.field_magnitude;
  report->dip_deg = fit.dip_deg;
  report->coverage = fit.coverage;
  report->norm_spread_after = fit.norm_spread_after;
  report->hard_iron_std = fit.hard_iron_std;
  report->rotation_std_deg = fit.rotation_std_deg;
  for (const std::string& w : fit.warnings) {
    report->warnings += (report->warnings.empty() ? "" : "; ") + w;
  }
  Calibration cal;
  cal.mag_hard_iron = fit.hard_iron;
  cal.mag_soft_iron = fit.soft_iron;
  cal.q_imu_mag = fit.q_imu_mag;
  return cal.Apply(log);
}

}  // namespace

SmootherResult Smooth(const ImuLog& log_in, const SmootherParams& p) {
  const auto t_start = std::chrono::steady_clock::now();
  p.Validate("Smooth()");
  log_in.Validate("smoother input");
  if (log_in.size() < kMinSamples) {
    throw Error("smoother input: needs at least " + std::to_string(kMinSamples) + " samples, got " +
                std::to_string(log_in.size()));
  }
  StageTimes times;
  SelfCalibrationReport report;
  StageClock clock;
  const std::optional<ImuLog> corrected = SelfCalibrate(log_in, p, &report);
  clock.Add(&times.self_calibration);
  // A log whose magnetometer was found uncalibrated has its accelerometer bias estimated too.
  const SmootherParams& q = report.decision == "applied" ? WithAccBias(p) : p;
  SmootherResult result = SmoothAsGiven(corrected ? *corrected : log_in, q, &times);
  result.summary.self_calibration = std::move(report);
  result.summary.stage_times = times;
  result.summary.total_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return result;
}

}  // namespace mimu::smoother
