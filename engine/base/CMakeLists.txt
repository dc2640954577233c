# engine/base: the vocabulary every part shares: the error policy, the configuration (EngineConfig, check_config) and the allocator setting for programs that load many scenarios.
target_sources(umbra_core PRIVATE
  src/config.cpp
  src/memory.cpp
)
target_include_directories(umbra_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
