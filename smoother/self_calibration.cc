// The held-out test of smoother/self_calibration.h. The calibration itself runs in Smooth()
// (smoother.cc), which owns the smoothing passes.
#include "smoother/self_calibration.h"

#include <algorithm>
#include <cmath>

#include "calib/acc_static.h"
#include "calib/gyro_bias.h"
#include "core/error.h"
#include "core/format.h"
#include "core/signal.h"

namespace mimu::smoother {

const io::Choices<SelfCalibrationMode>& SelfCalibrationModeChoices() {
  static const io::Choices<SelfCalibrationMode> kModes = {{"off", SelfCalibrationMode::kOff},
                                                          {"auto", SelfCalibrationMode::kAuto}};
  return kModes;
}

namespace {

/// At most this many readings per fold enter the algebraic fit (evenly strided).
constexpr size_t kMaxFoldPoints = 5000;

std::vector<Vec3> Strided(const std::vector<Vec3>& x, size_t max_points) {
  if (x.size() <= max_points) return x;
  std::vector<Vec3> out;
  const double step = static_cast<double>(x.size()) / max_points;
  for (size_t i = 0; i < max_points; ++i) out.push_back(x[static_cast<size_t>(i * step)]);
  return out;
}

}  // namespace

bool LooksUncalibrated(const ImuLog& log, const SelfCalibrationParams& p,
                       SelfCalibrationReport* report) {
  // Readings by block; even blocks form fold 0, odd ones fold 1.
  std::vector<std::vector<Vec3>> blocks;
  for (int k = 0; k < log.size(); ++k) {
    const Vec3 m = log.mag.row(k).transpose();
    if (!m.allFinite() || !(m.norm() > 0.0)) continue;
    const size_t b = static_cast<size_t>(std::floor((log.t[k] - log.t[0]) / p.block_s));
    if (blocks.size() <= b) blocks.resize(b + 1);
    blocks[b].push_back(m);
  }
  std::vector<Vec3> fold[2];
  for (size_t b = 0; b < blocks.size(); ++b) {
    fold[b % 2].insert(fold[b % 2].end(), blocks[b].begin(), blocks[b].end());
  }
  if (fold[0].size() < 10 || fold[1].size() < 10) {
    report->decision = "not tested";
    report->reason = "the log is too short for the held-out test (two blocks of " +
                     std::to_string(p.block_s) + " s)";
    return false;
  }
  // The spread is taken within each block, about the block's median: a disturbed region that
  // the log stays in for a while changes the magnitude for a whole block, which no calibration
  // is asked to explain. Each block's magnitudes and their median, as read:
  std::vector<std::vector<double>> norm(blocks.size());
  std::vector<double> med(blocks.size(), 0.0);
  for (size_t k = 0; k < blocks.size(); ++k) {
    for (const Vec3& m : blocks[k]) norm[k].push_back(m.norm());
    if (!norm[k].empty()) med[k] = Median(norm[k]);
  }
  // The white noise in the same units as the spread: for Gaussian noise of relative std σ,
  // median |F/F_block − 1| = 0.674 σ and median |ΔΔF| / F_block = 0.674 √6 σ.
  std::vector<double> second_diff;
  for (size_t k = 0; k < blocks.size(); ++k) {
    const std::vector<double>& F = norm[k];
    for (size_t i = 1; i + 1 < F.size(); ++i) {
      second_diff.push_back(std::abs(F[i + 1] - 2.0 * F[i] + F[i - 1]) / med[k]);
    }
  }
  report->noise_spread = second_diff.empty() ? 0.0 : Median(second_diff) / std::sqrt(6.0);
  std::vector<double> before, after;
  for (int f = 0; f < 2; ++f) {
    Vec3 b;
    Mat3 A;
    double F = 0.0;
    if (!calib::FitEllipsoidAlgebraic(Strided(fold[1 - f], kMaxFoldPoints), &b, &A, &F)) {
      report->decision = "not tested";
      report->reason = "no ellipsoid fits the readings of one fold";
      return false;
    }
    for (size_t k = f; k < blocks.size(); k += 2) {
      if (blocks[k].empty()) continue;
      std::vector<double> corrected;
      for (const Vec3& m : blocks[k]) corrected.push_back((A * (m - b)).norm());
      const double med_cor = Median(corrected);
      for (size_t i = 0; i < corrected.size(); ++i) {
        before.push_back(std::abs(norm[k][i] / med[k] - 1.0));
        after.push_back(std::abs(corrected[i] / med_cor - 1.0));
      }
    }
  }
  report->spread_before = Median(before);
  report->spread_after = Median(after);
  // The spread beyond the noise, in quadrature (noise and calibration error add as variances).
  const double n2 = report->noise_spread * report->noise_spread;
  const double excess_before2 = report->spread_before * report->spread_before - n2;
  const double excess_after2 = std::max(0.0, report->spread_after * report->spread_after - n2);
  if (!(excess_before2 > n2)) {
    report->decision = "not needed";
    report->reason =
        "the magnitude spreads no more than the magnetometer's noise allows: nothing for a "
        "calibration to explain";
    return false;
  }
  if (std::sqrt(excess_after2) <= p.max_spread_ratio * std::sqrt(excess_before2)) return true;
  report->decision = "not needed";
  report->reason =
      "an ellipsoid fitted on half of the log does not explain the other half's "
      "magnitude spread";
  return false;
}

std::optional<Mat3> DecideGyroScale(const ImuLog& log, const GyroScaleSelfCalibrationParams& p,
                                    GyroScaleReport* report) {
  if (!p.test) {
    report->decision = "off";
    return std::nullopt;
  }
  calib::GyroBiasEstimate bias;
  try {
    bias = calib::EstimateGyroBias(log, p.static_poses);
  } catch (const Error& e) {
    report->decision = "not tested";
    report->reason = e.what();
    return std::nullopt;
  }
  // Consecutive poses give at most one rotation each: too few poses, and no fit is made.
  const int most_rotations = static_cast<int>(bias.intervals.size()) - 1;
  if (most_rotations < p.fit.min_rotations) {
    report->decision = "not tested";
    report->reason = std::to_string(bias.intervals.size()) + " static poses: at most " +
                     std::to_string(std::max(most_rotations, 0)) +
                     " rotations between static poses, " + std::to_string(p.fit.min_rotations) +
                     " needed";
    return std::nullopt;
  }
  // The poses' up directions from the accelerometer calibrated on the same poses when they
  // determine it (as `mimu calibrate --gyro-scale` does): the raw accelerometer's own errors
  // would otherwise stay in the mismatch.
  const calib::AccStaticFit acc = calib::FitAccelerometerStatic(log, p.static_poses);
  const MatX3 up =
      acc.ok ? MatX3((log.acc.rowwise() - acc.bias.transpose()) * acc.scale.transpose()) : log.acc;
  const calib::GyroScaleFit fit = calib::FitGyroScale(log, up, bias.bias, p.static_poses, p.fit);
  report->rotations = fit.rotations;
  if (!fit.ok) {
    report->decision = "not tested";
    report->reason = fit.why_not;
    return std::nullopt;
  }
  report->rms_before_deg = fit.rms_before_deg;
  report->rms_after_deg = fit.rms_after_deg;
  report->scale = fit.scale;
  if (fit.rms_before_deg < p.min_mismatch_deg) {
    report->decision = "not needed";
    report->reason = "the static poses' up directions follow the gyro within " +
                     FormatFixed(fit.rms_before_deg, 3) + " deg rms (" +
                     FormatFixed(p.min_mismatch_deg, 3) + " needed for a correction)";
    return std::nullopt;
  }
  if (fit.rms_after_deg > p.max_rms_ratio * fit.rms_before_deg) {
    report->decision = "not needed";
    report->reason =
        "a scale fitted to the rotations between the static poses does not explain "
        "their up directions' mismatch";
    return std::nullopt;
  }
  report->decision = "applied";
  report->reason =
      "the static poses' up directions follow the gyro only with the scale fitted "
      "to the rotations between them";
  return fit.scale;
}

}  // namespace mimu::smoother
