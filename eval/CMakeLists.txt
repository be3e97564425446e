# mimu_eval: metrics, BROAD runner, tables, method dispatch, paper tests A–E (no globs).
add_library(mimu_eval
  metrics.cc
  broad_runner.cc
  broad_diagnostics.cc
  broad_reference.cc
  tables.cc
  estimators.cc
  filter_config.cc
  paper_tests.cc
  data_paths.cc
  calibration_json.cc
  calibration_scoring.cc
  alignment_scoring.cc
  alignment_json.cc
  aligned_scoring.cc
  reference_quality.cc
  report.cc
  results.cc
  evaluation_report.cc
)
mimu_library_interface(mimu_eval eval)
target_link_libraries(mimu_eval PUBLIC mimu_core mimu_calib mimu_filters mimu_smoother mimu_sim
                                Threads::Threads)
# Where the toolkit's own data and the BROAD recordings are by default (data_paths.h); the one
# place the BROAD directory is configured (apps, tests and benchmarks call DefaultBroadDir()).
set(MIMU_BROAD_DIR "${PROJECT_SOURCE_DIR}/../shared/broad" CACHE PATH
    "BROAD recordings (overridable at run time with $MIMU_BROAD_DIR)")
set_source_files_properties(data_paths.cc PROPERTIES COMPILE_DEFINITIONS
  "MIMU_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\";MIMU_DEFAULT_BROAD_DIR=\"${MIMU_BROAD_DIR}\"")
