# `cmake --install`: headers, the static libraries and a CMake package with
# components, so that a program links only the part it needs (docs/api.md):
#   find_package(umbra COMPONENTS core)     umbra::core (+ umbra::kernels): Eigen, TBB, nanoflann
#   find_package(umbra COMPONENTS io)       umbra::io: adds pugixml, yaml-cpp, octomap, PROJ
#   find_package(umbra COMPONENTS polygon)  umbra::polygon: adds GEOS
# Without COMPONENTS, all three.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(UMBRA_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/umbra CACHE STRING
    "Where the CMake package (umbraConfig.cmake) is installed, relative to the prefix")

# One export set per component; umbraConfig.cmake loads those asked for.
# umbra_octomap is an INTERFACE target that umbra_io links privately; a
# static library's private links are part of its link interface
# ($<LINK_ONLY:...>), so it is exported with it.
install(TARGETS umbra_kernels umbra_core EXPORT umbraCoreTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS umbra_io umbra_octomap EXPORT umbraIoTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS umbra_polygon EXPORT umbraPolygonTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# Headers of every part into one include/umbra/ (their names are unique).
foreach(dir kernels engine/base engine/road engine/occlusion engine/grid engine/replay engine/safety
            engine/planning engine/api engine/io engine/polygon)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
          FILES_MATCHING PATTERN "*.hpp")
endforeach()
foreach(component Core Io Polygon)
  install(EXPORT umbra${component}Targets NAMESPACE umbra:: DESTINATION ${UMBRA_INSTALL_CMAKEDIR})
endforeach()
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/umbraConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/umbraConfig.cmake
                              INSTALL_DESTINATION ${UMBRA_INSTALL_CMAKEDIR})
# 0.x: minor versions may break the API.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/umbraConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/umbraConfig.cmake ${PROJECT_BINARY_DIR}/umbraConfigVersion.cmake
        DESTINATION ${UMBRA_INSTALL_CMAKEDIR})
