# samples/embed/core_only: an embedding that needs only the core component
# (Eigen, TBB, nanoflann): a road built in code, obstacles as boxes, no file
# readers, no GEOS. Built on its own against an installed umbra, as the
# install test does:
#   cmake -S samples/embed/core_only -B /tmp/core_only -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.20)
project(umbra_core_only_sample LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
find_package(umbra 0.1 REQUIRED COMPONENTS core)
# The core component must not have brought the other components' libraries.
foreach(other umbra::io umbra::polygon GEOS::geos_c pugixml::pugixml pugixml yaml-cpp octomap)
  if(TARGET ${other})
    message(FATAL_ERROR "find_package(umbra COMPONENTS core) defined ${other}")
  endif()
endforeach()
add_executable(core_only core_only.cpp)
target_link_libraries(core_only PRIVATE umbra::core)
