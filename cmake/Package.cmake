# The installed CMake package: `cmake --install build --prefix P` puts the libraries, their
# headers (P/include/mimukit/<folder>/, so "core/types.h" includes resolve as in the tree), the
# `mimu` binary and P/lib/cmake/mimukit/ with mimukitConfig.cmake, so that a consumer's
# find_package(mimukit) gives mimukit::core, ::sim, ::filters, ::calib, ::smoother, ::eval.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# Where the headers go under the prefix; the include directory of every exported target.
set(MIMU_INSTALL_INCLUDEDIR "${CMAKE_INSTALL_INCLUDEDIR}/mimukit")
set(MIMU_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/mimukit")

# mimu_library_interface(<target> <folder>): the include directory (the source tree in the
# build, the installed headers in the package), the exported name mimukit::<folder> (also as
# an alias in the build, so in-tree and installed code name it alike), and the install rules
# of the library and of <folder>'s headers.
function(mimu_library_interface target folder)
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                              $<INSTALL_INTERFACE:${MIMU_INSTALL_INCLUDEDIR}>)
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${folder})
  add_library(mimukit::${folder} ALIAS ${target})
  install(TARGETS ${target} EXPORT mimukitTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${MIMU_INSTALL_INCLUDEDIR}/${folder}
          FILES_MATCHING PATTERN "*.h")
endfunction()

# Called once after every library and the binary are defined (top-level CMakeLists.txt).
function(mimu_install_package)
  install(EXPORT mimukitTargets NAMESPACE mimukit:: DESTINATION ${MIMU_INSTALL_CMAKEDIR})
  configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/mimukitConfig.cmake.in
                                ${PROJECT_BINARY_DIR}/mimukitConfig.cmake
                                INSTALL_DESTINATION ${MIMU_INSTALL_CMAKEDIR})
  # 0.x: a minor version may break the API, so only the same minor version is compatible.
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/mimukitConfigVersion.cmake
                                   COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/mimukitConfig.cmake
                ${PROJECT_BINARY_DIR}/mimukitConfigVersion.cmake
          DESTINATION ${MIMU_INSTALL_CMAKEDIR})
endfunction()
