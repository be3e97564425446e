# Calibration benchmarks (issue 13's figures): wall time of CalibrateFromLog on 100 000
# simulated samples, the magnetometer norm spread before/after on every BROAD trial, and the
# errors against the simulator's truth per seed, clean and 10 % disturbed; issue 14's alignment
# figures: against the simulator's truth, and on BROAD (the dataset's own alignment, recovery of
# a known body rotation and delay, wall time on 100 000 samples).
mimu_add_bench(calib_bench SOURCES calib_bench.cc LIBS mimu_calib mimu_sim)
mimu_add_bench(broad_calibration SOURCES broad_calibration.cc LIBS mimu_calib mimu_eval
  CLI11::CLI11)
mimu_add_bench(sim_calibration SOURCES sim_calibration.cc LIBS mimu_calib mimu_eval CLI11::CLI11)
mimu_add_bench(sim_alignment SOURCES sim_alignment.cc LIBS mimu_calib mimu_eval CLI11::CLI11)
mimu_add_bench(broad_alignment SOURCES broad_alignment.cc LIBS mimu_calib mimu_eval mimu_sim
  CLI11::CLI11)
