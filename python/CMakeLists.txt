# The Python module `mimukit` (pybind11 + numpy, Debian's python3-pybind11 / pybind11-dev and
# python3-numpy): one extension `_mimukit` plus the package's __init__.py, built into
# ${PROJECT_BINARY_DIR}/python/mimukit so `PYTHONPATH=build/python python3 -c "import mimukit"`
# works from the build tree. Optional: without pybind11 (or numpy) it is skipped with a message.

# The interpreter the module is built for and tested with: Debian's (which has numpy) unless the
# caller names one, since a python3 earlier on PATH (pyenv, a venv) may lack numpy.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3 QUIET COMPONENTS Interpreter Development.Module)
set(_mimu_py_missing "")
if(Python_FOUND)
  find_package(pybind11 CONFIG QUIET)
  if(NOT pybind11_FOUND)
    set(_mimu_py_missing "pybind11 (Debian: pybind11-dev python3-pybind11)")
  else()
    execute_process(COMMAND ${Python_EXECUTABLE} -c "import numpy"
                    RESULT_VARIABLE _mimu_numpy_rc OUTPUT_QUIET ERROR_QUIET)
    if(NOT _mimu_numpy_rc EQUAL 0)
      set(_mimu_py_missing "numpy for ${Python_EXECUTABLE} (Debian: python3-numpy)")
    endif()
  endif()
else()
  set(_mimu_py_missing "Python 3 with its headers (Debian: python3-dev)")
endif()

# ON (the default): build the module when pybind11 and numpy are there, else skip it with a
# message; it is not cached as OFF when they are missing, so installing them and re-running
# cmake builds it. OFF: never build it.
option(MIMU_BUILD_PYTHON "Build the Python module mimukit when pybind11 and numpy are found" ON)
if(NOT MIMU_BUILD_PYTHON)
  return()
endif()
if(NOT _mimu_py_missing STREQUAL "")
  message(STATUS "mimukit: Python module not built: missing ${_mimu_py_missing}; install it "
                 "(or run scripts/install_deps.sh) and re-run cmake")
  return()
endif()
message(STATUS "mimukit: Python module for ${Python_EXECUTABLE} (${Python_VERSION})")

# The extension is a shared object that links the static toolkit libraries into itself.
set_target_properties(mimu_core mimu_sim mimu_filters mimu_calib mimu_smoother mimu_eval
                      PROPERTIES POSITION_INDEPENDENT_CODE ON)

set(MIMU_PYTHON_DIR ${PROJECT_BINARY_DIR}/python)
# NO_EXTRAS: no LTO (a slow link of a large module for no measurable gain here).
pybind11_add_module(_mimukit MODULE NO_EXTRAS mimukit_module.cc)
target_include_directories(_mimukit PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(_mimukit PRIVATE MIMU_VERSION="${PROJECT_VERSION}")
target_link_libraries(_mimukit PRIVATE mimu_core mimu_sim mimu_filters mimu_calib mimu_smoother
                                       mimu_eval)
set_target_properties(_mimukit PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${MIMU_PYTHON_DIR}/mimukit)
configure_file(mimukit/__init__.py ${MIMU_PYTHON_DIR}/mimukit/__init__.py @ONLY)

if(MIMU_BUILD_TESTS)
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import pytest"
                  RESULT_VARIABLE _mimu_pytest_rc OUTPUT_QUIET ERROR_QUIET)
  if(NOT _mimu_pytest_rc EQUAL 0)
    message(STATUS "mimukit: Python tests not registered: pytest missing for "
                   "${Python_EXECUTABLE} (Debian: python3-pytest)")
  else()
    # One ctest entry per test file, so ctest -j runs them side by side. -p no:cacheprovider:
    # pytest writes no .pytest_cache into the source tree.
    foreach(name IN ITEMS io simulate filter smooth calibrate align score errors readme)
      add_test(NAME python_${name}
               COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
                       ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_${name}.py)
      set_tests_properties(python_${name} PROPERTIES TIMEOUT 600 ENVIRONMENT
        "PYTHONPATH=${MIMU_PYTHON_DIR};MIMU_BIN=$<TARGET_FILE:mimu>;MIMU_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
    endforeach()
  endif()
endif()
