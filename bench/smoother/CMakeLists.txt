# Smoother benchmarks (issue 5's figures): BROAD accuracy table beside offline VQF, Google
# Benchmark wall time at 50 000 and 200 000 samples, peak memory of a 1 h log at 100 Hz, and
# the stage shares of `mimu smooth`'s path on one trial (smooth_stages).
mimu_add_bench(broad_smoother SOURCES broad_smoother.cc LIBS mimu_smoother mimu_eval mimu_calib
  CLI11::CLI11)
mimu_add_bench(smoother_bench SOURCES smoother_bench.cc LIBS mimu_smoother mimu_sim mimu_eval)
mimu_add_bench(smoother_memory SOURCES smoother_memory.cc LIBS mimu_smoother mimu_sim mimu_eval
  CLI11::CLI11)
mimu_add_bench(sim_self_calibration SOURCES sim_self_calibration.cc LIBS mimu_smoother mimu_eval
  mimu_sim CLI11::CLI11)
mimu_add_bench(hard_iron_evidence SOURCES hard_iron_evidence.cc LIBS mimu_smoother mimu_eval
  mimu_calib CLI11::CLI11)
mimu_add_bench(smooth_stages SOURCES smooth_stages.cc LIBS mimu_smoother mimu_eval CLI11::CLI11)
