mimu_add_bench(sim_bench SOURCES sim_bench.cc LIBS mimu_sim)
mimu_add_bench(test_e_threshold SOURCES test_e_threshold.cc LIBS mimu_eval)
