# engine/: the domain, one folder a part (docs/design.md, "Layout"). The parts
# build three libraries, split by what they depend on, as the installed
# package's components (find_package(umbra COMPONENTS ...)):
#   umbra_core    base road occlusion grid replay safety planning api
#                 (Eigen, TBB, nanoflann)
#   umbra_io      io: CommonRoad XML, Lanelet2 maps, YAML configuration, OctoMap, ego CSV
#                 (pugixml, yaml-cpp, octomap, PROJ)
#   umbra_polygon polygon: the exact-polygon variant (GEOS)
# Each part's folder holds include/umbra/ (public headers) and src/.
add_library(umbra_core)
add_library(umbra_io)
add_library(umbra_polygon)
foreach(part base road occlusion grid replay safety planning api io polygon)
  add_subdirectory(${part})
endforeach()

foreach(lib core io polygon)
  add_library(umbra::${lib} ALIAS umbra_${lib})
  set_target_properties(umbra_${lib} PROPERTIES EXPORT_NAME ${lib})
  target_link_libraries(umbra_${lib} PRIVATE $<BUILD_INTERFACE:umbra_options>)
  target_include_directories(umbra_${lib} INTERFACE $<INSTALL_INTERFACE:include>)
endforeach()
# base/src holds internal headers shared by the parts (tsan_sync.hpp).
target_include_directories(umbra_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/base/src)
target_link_libraries(umbra_core PUBLIC Eigen3::Eigen umbra_kernels PRIVATE nanoflann::nanoflann TBB::tbb)
target_link_libraries(umbra_io PUBLIC umbra_core PRIVATE pugixml::pugixml yaml-cpp umbra_octomap PROJ::proj)
target_link_libraries(umbra_polygon PUBLIC umbra_core PRIVATE GEOS::geos_c)
