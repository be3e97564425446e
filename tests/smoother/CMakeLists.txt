# Unit tests of the smoother's parts: preintegration, residuals (factors.h is included by
# factors_test.cc only, to keep its autodiff templates in one test translation unit),
# disturbance detection, parameter JSON, each stage of Smooth(), Smooth() on short exact logs.
mimu_add_test(smoother_unit_tests
  SOURCES
    covariance_test.cc
    disturbance_test.cc
    factors_test.cc
    params_test.cc
    preintegration_test.cc
    regression_test.cc
    smooth_test.cc
    stages_test.cc
  LIBS mimu_smoother Ceres::ceres)

# The smoother on the simulated standardized tests A-E (Fan, Li, Liu 2018, Section 3).
mimu_add_test(smoother_sim_tests
  SOURCES
    mag_delay_test.cc
    sim_test.cc
  LIBS mimu_smoother mimu_sim mimu_eval)

# The smoother on real data: BROAD trials (skipped without ../shared/broad) and the committed
# excerpt in data/broad_excerpt (always runs).
mimu_add_test(smoother_broad_tests
  SOURCES
    broad_test.cc
  LIBS mimu_smoother mimu_eval)
