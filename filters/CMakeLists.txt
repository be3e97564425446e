# mimu_filters: the online orientation filters (no globs).
add_library(mimu_filters
  bias_lowpass.cc
  dlkf.cc
  ekf.cc
  filter.cc
  gda.cc
  iecf.cc
  mag_rejection.cc
  mahony.cc
  orientation_filter.cc
)
target_include_directories(mimu_filters PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mimu_filters PUBLIC mimu_core)
