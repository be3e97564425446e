// Reader for BROAD dataset trials (Laidig et al., Data 6(7):72, 2021, CC BY 4.0): MATLAB 5 files
// with imu_gyr, imu_acc, imu_mag (N x 3), opt_quat (N x 4, [w x y z], IMU to ENU), opt_pos,
// movement (N x 1) and sampling_rate. BROAD has no time column: t_k = k / sampling_rate.
#ifndef MIMU_CORE_IO_BROAD_MAT_H_
#define MIMU_CORE_IO_BROAD_MAT_H_

#include <string>

#include "core/types.h"

namespace mimu::io {

struct BroadTrial {
  std::string name;         ///< file stem, e.g. "07_undisturbed_fast_rotation_B"
  double sampling_rate_hz;  ///< ≈ 285.7 Hz
  ImuLog imu;               ///< t, gyr (rad/s), acc (m/s²), mag (µT)
  /// Optical reference q_ES on the IMU timestamps, NaN rows where the markers were lost, with
  /// an extra column "movement" (1 where errors are evaluated) and gyr_bias absent.
  Trajectory reference;
  MatX3 opt_pos;  ///< optical position, m (NaN where lost)
};

/// Reads a BROAD .mat file. Throws mimu::Error naming the file and variable when the file is
/// unreadable, a variable is missing, has the wrong shape or type, or IMU data is not finite.
BroadTrial ReadBroadMat(const std::string& path);

/// The IMU part of a BROAD .mat file (sampling_rate and imu_*, with ReadBroadMat's checks of
/// them): the optical reference is not read (it is most of the file's variables).
ImuLog ReadBroadImu(const std::string& path);

/// Samples [first, first + count) of a trial, keeping the original timestamps t_k = k / rate
/// (so an excerpt's first sample is at first / rate, not 0). Throws mimu::Error when the range
/// is empty or outside the trial.
BroadTrial SliceBroadTrial(const BroadTrial& trial, int first, int count);

/// True when the path ends in ".mat" (case-insensitive): the CLI's dispatch between readers.
bool IsMatFile(const std::string& path);

/// Loads an IMU log from a CSV or BROAD .mat file (ReadBroadImu; dispatch on the extension).
ImuLog ReadImuAny(const std::string& path);

}  // namespace mimu::io

#endif  // MIMU_CORE_IO_BROAD_MAT_H_
