# Every dependency is a Debian package; scripts/install_deps.sh installs them all.
# mimu_require(<find_package name> <debian package> [extra find_package args])
macro(mimu_require name debpkg)
  find_package(${name} ${ARGN} QUIET)
  if(NOT ${name}_FOUND)
    message(FATAL_ERROR "mimukit needs ${name}: install the Debian package '${debpkg}' "
                        "(or run scripts/install_deps.sh)")
  endif()
endmacro()

mimu_require(Eigen3 libeigen3-dev 3.3 NO_MODULE)
mimu_require(Ceres libceres-dev)
# gflags is not ours: glog's CMake config finds it (find_dependency), and libgoogle-glog-dev
# depends on libgflags-dev.
mimu_require(glog libgoogle-glog-dev)
mimu_require(nlohmann_json nlohmann-json3-dev)
mimu_require(CLI11 libcli11-dev)
if(MIMU_BUILD_TESTS)
  mimu_require(GTest libgtest-dev)
endif()
if(MIMU_BUILD_BENCH)
  mimu_require(benchmark libbenchmark-dev)
endif()

find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(MATIO QUIET IMPORTED_TARGET matio)
endif()
if(NOT MATIO_FOUND)
  message(FATAL_ERROR "mimukit needs matio: install the Debian packages 'libmatio-dev' and "
                      "'pkg-config' (or run scripts/install_deps.sh)")
endif()
# zlib: the .mat reader inflates the headers of compressed variables to check them before
# matio allocates for them (core/io/broad_mat.cc).
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)
