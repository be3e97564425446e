mimu_add_test(eval_tests
  SOURCES
    metrics_test.cc
    broad_runner_test.cc
    broad_diagnostics_test.cc
    tables_test.cc
    paper_tests_test.cc
    filter_config_test.cc
    reference_quality_test.cc
    report_test.cc
  LIBS mimu_eval)
