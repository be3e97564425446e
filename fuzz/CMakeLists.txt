# libFuzzer targets for the readers of untrusted input (MIMU_BUILD_FUZZERS, clang only; the
# top-level CMakeLists.txt instruments every library with fuzzer-no-link,address,undefined).
# Each fuzz_<name> gets a seed corpus in ${CMAKE_CURRENT_BINARY_DIR}/seeds/<name>/: the first
# rows of the data/ CSVs (cut at configure time) and the files make_seeds writes at build time.
# scripts/ci_fuzz.sh runs them time-bounded.
set(MIMU_FUZZ_TARGETS imu_csv mocap_csv trajectory_csv broad_mat calibration_json
    alignment_json params_json)
set(MIMU_FUZZ_SEED_DIR "${CMAKE_CURRENT_BINARY_DIR}/seeds")

foreach(name ${MIMU_FUZZ_TARGETS})
  add_executable(fuzz_${name} fuzz_${name}.cc)
  target_link_libraries(fuzz_${name} PRIVATE mimu_eval)
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  file(MAKE_DIRECTORY "${MIMU_FUZZ_SEED_DIR}/${name}")
endforeach()

# Header and first rows of a data/ CSV as a seed: whole files are ~1 MB, far above what a
# mutation loop can use (the fuzzers run with -max_len 4096, scripts/ci_fuzz.sh).
set(MIMU_FUZZ_SEED_ROWS 24)  # data rows kept per cut seed
function(mimu_fuzz_cut_seed source target seed_name)
  file(STRINGS "${source}" lines LIMIT_COUNT ${MIMU_FUZZ_SEED_ROWS})
  list(JOIN lines "\n" text)
  file(WRITE "${MIMU_FUZZ_SEED_DIR}/${target}/${seed_name}" "${text}\n")
endfunction()
set(excerpt "${PROJECT_SOURCE_DIR}/data/broad_excerpt")
mimu_fuzz_cut_seed("${excerpt}/imu.csv" imu_csv broad_excerpt_imu.csv)
mimu_fuzz_cut_seed("${excerpt}/reference.csv" trajectory_csv broad_excerpt_reference.csv)
# The IMU log is a trajectory reader's plausible mistake (no quaternion columns).
mimu_fuzz_cut_seed("${excerpt}/imu.csv" trajectory_csv broad_excerpt_imu.csv)

add_executable(fuzz_make_seeds make_seeds.cc)
target_link_libraries(fuzz_make_seeds PRIVATE mimu_eval PkgConfig::MATIO)
target_include_directories(fuzz_make_seeds PRIVATE ${PROJECT_SOURCE_DIR})
add_custom_command(OUTPUT "${MIMU_FUZZ_SEED_DIR}/broad_mat/plain.mat"
  COMMAND fuzz_make_seeds "${MIMU_FUZZ_SEED_DIR}"
  DEPENDS fuzz_make_seeds
  COMMENT "Writing the generated fuzz seeds")
add_custom_target(fuzz_seeds ALL DEPENDS "${MIMU_FUZZ_SEED_DIR}/broad_mat/plain.mat")
