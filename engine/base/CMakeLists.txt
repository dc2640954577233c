# engine/base: the vocabulary every part shares: the error policy and the configuration (EngineConfig, check_config).
target_sources(umbra_core PRIVATE
  src/config.cpp
)
target_include_directories(umbra_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
