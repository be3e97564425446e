// Deterministic random numbers for the simulator. std::normal_distribution is
// implementation-defined, so the simulator draws its own normals from std::mt19937_64 (whose
// output sequence the standard fixes): a seed gives the same log on every platform.
//
// Independent streams: every consumer (sensor errors, mocap set-up, motion, each sensor's noise)
// gets its own generator derived from (seed, stream id, optional tag), so switching one noise
// source off or changing the scenario does not change the others' draws.
#ifndef MIMU_SIM_RANDOM_H_
#define MIMU_SIM_RANDOM_H_

#include <cstdint>
#include <random>
#include <string>

#include "core/conventions.h"

namespace mimu::sim {

/// Stream identifiers. Sensor and set-up streams depend on the seed only (never the scenario),
/// so a "calibration" log and a test log with the same seed come from the same sensor and rig.
enum class Stream : uint64_t {
  kSensorErrors = 1,  ///< biases, scale, misalignment, hard/soft iron, mag rotation
  kMocapSetup = 2,    ///< alignment, rigid body, lever arm, mocap origin
  kMotion = 3,        ///< scenario motion and environment geometry (tagged by scenario)
  kGyroNoise = 4,     ///< gyro white noise and bias random walk
  kAccNoise = 5,
  kMagNoise = 6,
  kMocapNoise = 7,  ///< mocap orientation/marker noise and dropouts
};

/// FNV-1a 64-bit hash of a string: a platform-independent tag for streams (std::hash is not).
uint64_t HashTag(const std::string& s);

class Rng {
 public:
  /// A generator for (seed, stream, tag); tag 0 for streams that do not depend on a scenario.
  Rng(uint64_t seed, Stream stream, uint64_t tag = 0);

  /// Uniform in [0, 1) with 53 random bits.
  double Uniform();
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  /// Standard normal (Box–Muller, both variates used).
  double Normal();
  /// Draws z, then y, then x: one order on every compiler (function arguments are evaluated in
  /// an unspecified order; this is the one gcc used, so existing seeds give the same data).
  Vec3 NormalVec3(double sigma) {
    const double z = Normal();
    const double y = Normal();
    const double x = Normal();
    return Vec3(x, y, z) * sigma;
  }
  /// Uniformly distributed rotation (Shoemake's method, Graphics Gems III).
  Quat UniformRotation();
  /// Exponential waiting time with the given rate (1/s); +inf for rate <= 0.
  double Exponential(double rate);

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace mimu::sim

#endif  // MIMU_SIM_RANDOM_H_
