include(GoogleTest)

# mimu_add_test(<name> SOURCES ... LIBS ...): one GoogleTest executable per library folder.
# Every test links mimu_eval for eval::DefaultBroadDir() (tests/test_util.h), the one lookup of
# the BROAD directory (cache variable MIMU_BROAD_DIR in eval/CMakeLists.txt).
function(mimu_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} mimu_eval GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    MIMU_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MIMU_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

# One test executable per library folder, each defined in tests/<folder>/CMakeLists.txt and
# listed here explicitly; package/ builds a consumer project against the installed package.
foreach(dir core sim filters calib smoother eval apps package)
  add_subdirectory(${dir})
endforeach()
