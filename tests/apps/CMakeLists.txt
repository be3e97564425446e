# CLI integration tests: run the built `mimu` binary (path from the build; $MIMU_BIN overrides).
mimu_add_test(apps_tests
  SOURCES
    cli_test.cc
    calibrate_cli_test.cc
    align_cli_test.cc
    eval_cli_test.cc
    imu_checks_cli_test.cc
    bad_input_cli_test.cc
    batch_cli_test.cc
    no_output_on_failure_cli_test.cc
  LIBS mimu_core mimu_smoother mimu_eval nlohmann_json::nlohmann_json PkgConfig::MATIO)
target_compile_definitions(apps_tests PRIVATE MIMU_BINARY="$<TARGET_FILE:mimu>")
add_dependencies(apps_tests mimu)
