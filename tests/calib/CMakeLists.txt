# Calibration and IMU <-> mocap alignment on hand-made and simulated logs.
mimu_add_test(calib_tests
  SOURCES
    alignment_test.cc
    calibrate_params_test.cc
    calibrate_test.cc
    hard_iron_segments_test.cc
    mag_ellipsoid_test.cc
    mag_sphere_test.cc
    marker_cluster_test.cc
    time_offset_test.cc
  LIBS mimu_calib mimu_sim mimu_eval)
