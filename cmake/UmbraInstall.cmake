# `cmake --install`: headers, the static libraries and a CMake package, so that
# find_package(umbra) gives umbra::engine and umbra::kernels (docs/api.md).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(UMBRA_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/umbra CACHE STRING
    "Where the CMake package (umbraConfig.cmake) is installed, relative to the prefix")

# umbra_octomap is an INTERFACE target that umbra_engine links privately; a
# static library's private links are part of its link interface
# ($<LINK_ONLY:...>), so it is exported with it.
install(TARGETS umbra_engine umbra_kernels umbra_octomap EXPORT umbraTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/engine/include/ ${PROJECT_SOURCE_DIR}/kernels/include/
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
install(EXPORT umbraTargets NAMESPACE umbra:: DESTINATION ${UMBRA_INSTALL_CMAKEDIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/umbraConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/umbraConfig.cmake
                              INSTALL_DESTINATION ${UMBRA_INSTALL_CMAKEDIR})
# 0.x: minor versions may break the API.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/umbraConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/umbraConfig.cmake ${PROJECT_BINARY_DIR}/umbraConfigVersion.cmake
        DESTINATION ${UMBRA_INSTALL_CMAKEDIR})
