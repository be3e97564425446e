# Calibration benchmarks (issue 13's figures): wall time of CalibrateFromLog on 100 000
# simulated samples, and the magnetometer norm spread before/after on every BROAD trial.
mimu_add_bench(calib_bench SOURCES calib_bench.cc LIBS mimu_calib mimu_sim)
mimu_add_bench(broad_calibration SOURCES broad_calibration.cc LIBS mimu_calib mimu_eval
  CLI11::CLI11)
