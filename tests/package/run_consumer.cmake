# The package test (cmake -P): installs the build into a fresh prefix, builds the consumer
# project (tests/package/consumer) against it with find_package(mimukit), runs it on a log and
# checks its trajectory equals the installed `mimu smooth` output byte for byte.
# Variables: BUILD_DIR (the mimukit build), SOURCE_DIR (the checkout), WORK_DIR (scratch),
# IMU_LOG (input log), LAUNCHER (compiler launcher, e.g. ccache; may be empty).
foreach(v BUILD_DIR SOURCE_DIR WORK_DIR IMU_LOG)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "run_consumer.cmake: -D${v}=... is required")
  endif()
endforeach()

function(run_checked what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message(STATUS "${what}:\n${out}${err}")
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (exit ${rc})")
  endif()
  set(LAST_OUTPUT "${out}" PARENT_SCOPE)
endfunction()

set(prefix "${WORK_DIR}/prefix")
set(consumer_build "${WORK_DIR}/consumer-build")
# A fresh prefix, so a file left by an earlier install cannot hide a missing install rule. The
# consumer's build dir is kept: only its one source file recompiles when the headers change.
file(REMOVE_RECURSE "${prefix}")
run_checked("install" ${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${prefix}")
foreach(f include/mimukit/core/types.h include/mimukit/smoother/smoother.h bin/mimu)
  if(NOT EXISTS "${prefix}/${f}")
    message(FATAL_ERROR "the install lacks ${prefix}/${f}")
  endif()
endforeach()

set(launcher_arg "")
if(LAUNCHER)
  set(launcher_arg "-DCMAKE_CXX_COMPILER_LAUNCHER=${LAUNCHER}")
endif()
run_checked("configure consumer" ${CMAKE_COMMAND} -S "${SOURCE_DIR}/tests/package/consumer"
            -B "${consumer_build}" -DCMAKE_BUILD_TYPE=Release "-DCMAKE_PREFIX_PATH=${prefix}"
            -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF ${launcher_arg})
# The package found must be the installed one, not the build tree.
if(NOT LAST_OUTPUT MATCHES "mimukit_DIR: ${prefix}/")
  message(FATAL_ERROR "the consumer did not find mimukit under ${prefix}")
endif()
run_checked("build consumer" ${CMAKE_COMMAND} --build "${consumer_build}")

set(lib_out "${WORK_DIR}/consumer_smoothed.csv")
set(cli_out "${WORK_DIR}/mimu_smoothed.csv")
set(params "${WORK_DIR}/one_thread.json")
file(REMOVE "${lib_out}" "${cli_out}")
file(WRITE "${params}" "{\"solver\": {\"num_threads\": 1}}\n")
run_checked("consumer" "${consumer_build}/consumer" "${IMU_LOG}" "${lib_out}")
run_checked("installed mimu smooth" "${prefix}/bin/mimu" smooth --input "${IMU_LOG}"
            --params "${params}" --out "${cli_out}")
execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files "${lib_out}" "${cli_out}"
                RESULT_VARIABLE same)
if(NOT same EQUAL 0)
  message(FATAL_ERROR "the consumer's trajectory ${lib_out} differs from mimu smooth's ${cli_out}")
endif()
message(STATUS "package test: the consumer's trajectory equals mimu smooth's byte for byte")
