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
mimu_library_interface(mimu_filters filters)
target_link_libraries(mimu_filters PUBLIC mimu_core)
