# One file per subcommand, listed explicitly (no globs, no existence checks: a subcommand that a
# stale configure step skipped would vanish from the binary without an error).
add_executable(mimu main.cc convert.cc score.cc simulate.cc filter.cc smooth.cc demo.cc
                    evaluate.cc params.cc calibrate.cc apply_calibration.cc align.cc
                    report.cc batch.cc)
target_include_directories(mimu PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(mimu PRIVATE mimu_core mimu_sim mimu_filters mimu_calib mimu_smoother
                                   mimu_eval CLI11::CLI11)
target_compile_definitions(mimu PRIVATE MIMU_VERSION="${PROJECT_VERSION}")
install(TARGETS mimu EXPORT mimukitTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
