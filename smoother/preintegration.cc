#include "smoother/preintegration.h"

#include <glog/logging.h>

#include <cmath>

namespace mimu::smoother {

KnotInterval Preintegrate(const ImuLog& log, int s0, int s1, const Vec3& bias_lin,
                          const PreintegrationNoise& noise) {
  CHECK_GE(s0, 0);
  CHECK_GT(s1, s0);
  CHECK_LT(s1, log.size());
  KnotInterval k;
  k.s0 = s0;
  k.s1 = s1;
  k.dt = log.t[s1] - log.t[s0];
  k.bias_lin = bias_lin;
  Quat dq = Quat::Identity();
  Mat3 J = Mat3::Zero();
  double rot_var = 0.0, dv_var = 0.0;
  const bool has_mag = log.has_mag();
  const double gyr_var_rate = noise.gyr_noise_density * noise.gyr_noise_density;
  const double acc_var_rate = noise.acc_noise_density * noise.acc_noise_density;
  for (int s = s0 + 1; s <= s1; ++s) {
    const double dts = log.t[s] - log.t[s - 1];
    const Vec3 w = log.gyr.row(s).transpose() - bias_lin;
    const Vec3 phi = w * dts;
    const Quat step = QuatExp(phi);
    // The accelerometer sample s covers (t_{s-1}, t_s] like gyro sample s: by default it is
    // taken as the mean over that interval (an IMU's decimation filter), i.e. rotated with
    // the mid-interval orientation ΔR_{s0,s-½}; with acc_at_sample_time it is a point sample
    // at t_s, rotated with ΔR_{s0,s} (as the simulator generates it).
    const Mat3 Rs = (noise.acc_at_sample_time ? Quat(dq * step) : Quat(dq * QuatExp(0.5 * phi)))
                        .toRotationMatrix();
    k.dv += Rs * (log.acc.row(s).transpose() * dts);
    k.J_dv_acc_bias -= Rs * dts;
    // J_k = Exp(φ_k)^T J_{k-1} − J_r(φ_k) Δt_k, with J_r(φ) ≈ I − ½[φ]x (|φ| ≪ 1 here).
    const Mat3 Rstep = step.toRotationMatrix();
    const Mat3 Jr_dt = (Mat3::Identity() - 0.5 * Skew(phi)) * dts;
    J = Rstep.transpose() * J - Jr_dt;
    // A scale error acts like a rate of +S ω: W maps s (row-major S) to S ω, W(r, 3r + c) =
    // ω_c, so column 3r + c of Jr_dt W is ω_c times column r of Jr_dt (the product without
    // its zero terms).
    k.J_scale = Rstep.transpose() * k.J_scale;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) k.J_scale.col(3 * r + c) += Jr_dt.col(r) * w[c];
    dq = (dq * step).normalized();
    // White noise: variance density²·Δt per sample; rate error: (ε |ω| Δt)².
    const double rate_err = noise.gyr_rate_error * w.norm() * dts;
    rot_var += gyr_var_rate * dts + rate_err * rate_err;
    dv_var += acc_var_rate * dts;
    if (has_mag) {
      const Mat3 R = dq.toRotationMatrix();
      const Vec3 m = log.mag.row(s).transpose();
      k.mag_mean += R * m;
      k.mag_rot_mean += R;
      for (int j = 0; j < 3; ++j)
        k.mag_outer_mean.block<3, 3>(0, 3 * j) += R.col(j) * m.transpose();
    }
  }
  const double n = static_cast<double>(s1 - s0);
  k.dR = dq;
  k.J_bias = J;
  k.rot_sigma = std::sqrt(rot_var);
  k.dv_sigma = std::sqrt(dv_var);
  if (has_mag) {
    k.mag_mean /= n;
    k.mag_rot_mean /= n;
    k.mag_outer_mean /= n;
  }
  return k;
}

}  // namespace mimu::smoother
