# Calibration benchmarks (issue 13's figures): wall time of CalibrateFromLog on 100 000
# simulated samples, the magnetometer norm spread before/after on every BROAD trial, and the
# errors against the simulator's truth per seed, clean and 10 % disturbed.
mimu_add_bench(calib_bench SOURCES calib_bench.cc LIBS mimu_calib mimu_sim)
mimu_add_bench(broad_calibration SOURCES broad_calibration.cc LIBS mimu_calib mimu_eval
  CLI11::CLI11)
mimu_add_bench(sim_calibration SOURCES sim_calibration.cc LIBS mimu_calib mimu_eval CLI11::CLI11)
mimu_add_bench(sim_alignment SOURCES sim_alignment.cc LIBS mimu_calib mimu_eval CLI11::CLI11)
