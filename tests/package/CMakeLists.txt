# The installed CMake package: install into a prefix under the build dir, build a consumer
# project against it and run it (run_consumer.cmake). Not a GoogleTest: it drives cmake itself.
# It needs every target built, which a ctest run after the build has.
add_test(NAME package_consumer
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
                 -DIMU_LOG=${PROJECT_SOURCE_DIR}/data/broad_excerpt/imu.csv
                 -DLAUNCHER=${CCACHE_PROGRAM} -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
set_tests_properties(package_consumer PROPERTIES TIMEOUT 600)
