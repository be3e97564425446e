# The batch smoother. All Ceres autodiff residuals are instantiated in problem.cc only
# (factors.h is included nowhere else in the library) to keep compile times down.
add_library(mimu_smoother
  covariance.cc
  disturbance.cc
  mag_delay.cc
  output.cc
  params.cc
  preintegration.cc
  problem.cc
  self_calibration.cc
  smoother.cc
  stages.cc
)
target_link_libraries(mimu_smoother PUBLIC mimu_core mimu_calib mimu_filters Ceres::ceres)
mimu_library_interface(mimu_smoother smoother)
