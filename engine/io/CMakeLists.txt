# engine/io: readers and writers of files: CommonRoad XML, Lanelet2 maps (PROJ), YAML configuration, OctoMap, occupancy grids (map_server YAML + PGM), PCD point clouds, ego CSV, obstacle CSV.
target_sources(umbra_io PRIVATE
  src/commonroad_reader.cpp
  src/commonroad_writer.cpp
  src/config_yaml.cpp
  src/csv_table.cpp
  src/obstacle_csv.cpp
  src/ego_csv.cpp
  src/evaluate_file.cpp
  src/lanelet2_osm.cpp
  src/lanelet2_projection.cpp
  src/lanelet2_reader.cpp
  src/lanelet2_tags.cpp
  src/lanelet2_topology.cpp
  src/octomap.cpp
  src/occupancy_grid.cpp
  src/point_cloud.cpp
  src/scenario_file.cpp
  src/xml_input.cpp
)
target_include_directories(umbra_io PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
