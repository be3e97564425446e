# Google Benchmark programs; each prints the figures an issue asks for.
# mimu_add_bench(<name> SOURCES ... LIBS ...). The BROAD directory is eval::DefaultBroadDir().
function(mimu_add_bench name)
  cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${B_SOURCES})
  target_link_libraries(${name} PRIVATE ${B_LIBS} benchmark::benchmark)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
endfunction()

foreach(dir core sim filters smoother calib)
  add_subdirectory(${dir})
endforeach()
