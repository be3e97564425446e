# Unit tests of the filters on synthetic logs.
mimu_add_test(filters_tests
  SOURCES
    components_test.cc
    filters_test.cc
    params_test.cc
  LIBS mimu_filters)

# The paper's qualitative findings on the simulated tests, and real-data (BROAD) bounds.
mimu_add_test(filters_paper_tests
  SOURCES
    broad_test.cc
    paper_test.cc
  LIBS mimu_filters mimu_sim mimu_eval)
