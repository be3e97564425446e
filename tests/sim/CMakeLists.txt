mimu_add_test(sim_tests
  SOURCES
    magnetic_test.cc
    scenario_id_test.cc
    motion_test.cc
    params_test.cc
    scenarios_test.cc
    sensors_test.cc
  LIBS mimu_sim)
