#include "core/imu_checks.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.h"
#include "core/io/broad_mat.h"
#include "core/io/csv.h"
#include "core/signal.h"

// Rows in the messages are data rows counted from 1 (the CSV's line after the header is row 1).
namespace mimu {
namespace {

std::string Num(double v, int precision = 3) {
  std::ostringstream s;
  s.precision(precision);
  s << v;
  return s.str();
}

std::vector<double> RowNorms(const MatX3& m) {
  std::vector<double> n(m.rows());
  for (Eigen::Index i = 0; i < m.rows(); ++i) n[i] = m.row(i).norm();
  return n;
}

/// The median sample interval, s (0 for fewer than 3 samples: no gap can be told).
double MedianInterval(const ImuLog& log) {
  const int n = log.size();
  if (n < 3) return 0.0;
  std::vector<double> dt(n - 1);
  for (int i = 1; i < n; ++i) dt[i - 1] = log.t[i] - log.t[i - 1];
  return Median(dt);
}

void CheckSaturation(const char* name, const MatX3& m, const std::string& src,
                     const ImuCheckParams& p, std::vector<std::string>* out) {
  const char* axes = "xyz";
  for (int a = 0; a < 3; ++a) {
    if (m.rows() < p.saturation_run) continue;
    const double hi = m.col(a).maxCoeff(), lo = m.col(a).minCoeff();
    if (hi == lo) continue;  // a constant axis (e.g. an ideal simulation) is not saturation
    // The longest run of a repeated value other than the extremes: a sensor sampled slower
    // than the log (BROAD's magnetometer) holds each reading for a few rows, which is not
    // saturation; a flat top must be much longer than that.
    int hold = 0, run = 0;
    for (Eigen::Index i = 1; i < m.rows(); ++i) {
      run = m(i, a) == m(i - 1, a) ? run + 1 : 0;
      if (m(i, a) != hi && m(i, a) != lo) hold = std::max(hold, run + 1);
    }
    const int needed = std::max(p.saturation_run, 2 * hold + 1);
    for (double extreme : {hi, lo}) {
      int best = 0, at = -1;
      run = 0;
      for (Eigen::Index i = 0; i < m.rows(); ++i) {
        run = m(i, a) == extreme ? run + 1 : 0;
        if (run > best) {
          best = run;
          at = static_cast<int>(i) - run + 1;
        }
      }
      if (best >= needed) {
        out->push_back(src + ": " + name + "_" + axes[a] + " sits at its extreme " +
                       Num(extreme, 6) + " for " + std::to_string(best) +
                       " consecutive samples from row " + std::to_string(at + 1) +
                       " (other values repeat for at most " + std::to_string(hold) +
                       "): the sensor is probably saturated there");
      }
    }
  }
}

}  // namespace

std::vector<std::string> CheckImuLog(const ImuLog& log, const std::string& src,
                                     const ImuCheckParams& p) {
  std::vector<std::string> out;
  if (log.size() == 0) return out;
  const std::string gaps = DescribeGaps(log, src, p);
  if (!gaps.empty()) out.push_back(gaps);
  const double gyr_high = Quantile(RowNorms(log.gyr), 0.999);
  if (gyr_high > p.max_gyr_rad_s) {
    out.push_back(src + ": the gyroscope's 99.9th percentile rate is " + Num(gyr_high) +
                  " rad/s (" + Num(gyr_high * kRadToDeg) +
                  " deg/s), beyond any MEMS gyro's range in rad/s: the log is probably in "
                  "deg/s; the toolkit expects rad/s");
  }
  const double acc_med = Median(RowNorms(log.acc));
  if (acc_med > 0.8 && acc_med < 1.25) {
    out.push_back(src + ": the accelerometer's median norm is " + Num(acc_med) +
                  ", gravity in g: the toolkit expects m/s² (multiply by 9.81)");
  } else if (acc_med < p.min_acc_norm || acc_med > p.max_acc_norm) {
    out.push_back(src + ": the accelerometer's median norm is " + Num(acc_med) +
                  " m/s², far from gravity's 9.81: check its unit and scale");
  }
  if (log.has_mag()) {
    const double mag_med = Median(RowNorms(log.mag));
    std::string unit;
    if (mag_med > 0.15 && mag_med < 1.0) unit = "gauss (multiply by 100)";
    if (mag_med > 150.0 && mag_med < 1000.0) unit = "milligauss (divide by 10)";
    if (mag_med > 15000.0 && mag_med < 100000.0) unit = "nT (divide by 1000)";
    if (!unit.empty()) {
      out.push_back(src + ": the magnetometer's median norm is " + Num(mag_med) +
                    ", the earth's field in " + unit + ": the toolkit expects µT");
    } else if (mag_med < p.min_mag_norm || mag_med > p.max_mag_norm) {
      out.push_back(src + ": the magnetometer's median norm is " + Num(mag_med) +
                    " µT, far from the earth's 22–67 µT: check its unit and calibration");
    }
  }
  CheckSaturation("gyr", log.gyr, src, p, &out);
  CheckSaturation("acc", log.acc, src, p, &out);
  if (log.has_mag()) CheckSaturation("mag", log.mag, src, p, &out);
  return out;
}

std::string DescribeUnterminatedCsv(const std::string& path, int rows) {
  if (io::IsMatFile(path) || !io::EndsWithoutNewline(path)) return "";
  return path + ": the last line (row " + std::to_string(rows) +
         ") does not end with a newline: if the file was cut short (an interrupted copy or "
         "write), its last values may be cut too";
}

std::vector<std::string> CheckImuFile(const ImuLog& log, const std::string& path,
                                      const ImuCheckParams& p) {
  std::vector<std::string> out;
  const std::string cut = DescribeUnterminatedCsv(path, log.size());
  if (!cut.empty()) out.push_back(cut);
  const std::vector<std::string> more = CheckImuLog(log, path, p);
  out.insert(out.end(), more.begin(), more.end());
  return out;
}

std::vector<LogSegment> GapSegments(const ImuLog& log, const ImuCheckParams& p) {
  const int n = log.size();
  const double med = MedianInterval(log);
  std::vector<LogSegment> out;
  LogSegment cur;
  for (int i = 1; i < n && med > 0.0; ++i) {
    if (log.t[i] - log.t[i - 1] > p.gap_periods * med) {
      cur.end = i;
      out.push_back(cur);
      cur.begin = i;
    }
  }
  cur.end = n;
  out.push_back(cur);
  return out;
}

std::string DescribeGaps(const ImuLog& log, const std::string& src, const ImuCheckParams& p) {
  const double med = MedianInterval(log);
  if (med <= 0.0) return "";
  int gaps = 0, first = -1;
  double longest = 0.0;
  for (int i = 1; i < log.size(); ++i) {
    const double d = log.t[i] - log.t[i - 1];
    if (d > p.gap_periods * med) {
      if (first < 0) first = i;
      ++gaps;
      longest = std::max(longest, d);
    }
  }
  if (gaps == 0) return "";
  return src + ": " + std::to_string(gaps) + " timestamp gap(s) longer than " + Num(p.gap_periods) +
         " sample periods (median " + Num(1e3 * med) + " ms), the first before row " +
         std::to_string(first + 1) + " (t = " + Num(log.t[first], 6) +
         " s, after t = " + Num(log.t[first - 1], 6) + " s), the longest " + Num(longest) +
         " s: dropped packets or a paused recording";
}

ImuLog SliceImuLog(const ImuLog& log, int begin, int end) {
  if (begin < 0 || end > log.size() || begin >= end) {
    throw Error("samples [" + std::to_string(begin) + ", " + std::to_string(end) +
                ") are empty or outside the log's " + std::to_string(log.size()));
  }
  const int n = end - begin;
  ImuLog out = log;
  out.t = log.t.segment(begin, n);
  out.gyr = log.gyr.middleRows(begin, n);
  out.acc = log.acc.middleRows(begin, n);
  out.mag = log.has_mag() ? MatX3(log.mag.middleRows(begin, n)) : MatX3(0, 3);
  return out;
}

}  // namespace mimu
