// Plausibility checks of an IMU log as it enters the toolkit (issue 17's first slice): things a
// log can get wrong that the format does not forbid and that would otherwise give a plausible
// wrong result. Each finding says where (row, time) and the evidence. The subcommands print
// them as warnings on stderr, or refuse the log with --strict (apps/commands.h ReadImuChecked).
//
//   timestamps     gaps longer than gap_periods median sample intervals
//   gyroscope      rates beyond any MEMS gyro's range in rad/s (the log is likely in deg/s)
//   accelerometer  a median norm near 1 (in g, not m/s²) or far from 9.81
//   magnetometer   a median norm that means gauss, milligauss or nT instead of µT, or far
//                  from the earth's 22–67 µT
//   saturation     runs of samples at an axis' extreme value (a flat top)
//   file end       a CSV whose last line has no newline (CheckImuFile): a file cut short
//                  reads as valid when the cut falls inside a number
#ifndef MIMU_CORE_IMU_CHECKS_H_
#define MIMU_CORE_IMU_CHECKS_H_

#include <string>
#include <vector>

#include "core/types.h"

namespace mimu {

struct ImuCheckParams {
  /// A timestamp step longer than this many median sample intervals is a gap (default 5).
  double gap_periods = 5.0;
  /// Rates above this in the 99.9th percentile of |ω| cannot be rad/s, rad/s (default 35 ≈
  /// 2000 °/s, the largest range of common MEMS gyros).
  double max_gyr_rad_s = 35.0;
  /// The accelerometer's median norm must lie within these, m/s² (defaults 7 and 13: gravity
  /// plus hand-held motion; a norm near 1 means g).
  double min_acc_norm = 7.0, max_acc_norm = 13.0;
  /// The magnetometer's median norm must lie within these, µT (defaults 15 and 100: the earth's
  /// field is 22–67 µT, plus a calibration's or a building's deviation).
  double min_mag_norm = 15.0, max_mag_norm = 100.0;
  /// A run of at least this many consecutive samples exactly at an axis' largest or smallest
  /// value, and more than twice the longest repeat of any other value (a sensor sampled
  /// slower than the log holds its readings), is saturation (default 5).
  int saturation_run = 5;
};

/// The findings for `log` (empty when none), each one line starting with `source`.
std::vector<std::string> CheckImuLog(const ImuLog& log, const std::string& source,
                                     const ImuCheckParams& p = {});

/// The finding for a CSV file (not a .mat) that does not end with a newline
/// (io::EndsWithoutNewline), `rows` data rows having been read from it; "" when it does.
std::string DescribeUnterminatedCsv(const std::string& path, int rows);

/// CheckImuLog's findings for a log read from the file `path`, after the file's own
/// (DescribeUnterminatedCsv).
std::vector<std::string> CheckImuFile(const ImuLog& log, const std::string& path,
                                      const ImuCheckParams& p = {});

/// A stretch of a log between timestamp gaps: samples [begin, end).
struct LogSegment {
  int begin = 0, end = 0;
};
/// The log cut at every timestamp gap (a step longer than p.gap_periods median sample
/// intervals, as CheckImuLog reports it): one segment when there is none.
std::vector<LogSegment> GapSegments(const ImuLog& log, const ImuCheckParams& p = {});
/// CheckImuLog's line about the gaps ("" when none).
std::string DescribeGaps(const ImuLog& log, const std::string& source,
                         const ImuCheckParams& p = {});
/// Samples [begin, end) of a log, timestamps kept. Throws mimu::Error when out of range.
ImuLog SliceImuLog(const ImuLog& log, int begin, int end);

}  // namespace mimu

#endif  // MIMU_CORE_IMU_CHECKS_H_
