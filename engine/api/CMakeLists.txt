# engine/api: the embedding facade (Engine): grid model and safety module behind one object.
target_sources(umbra_core PRIVATE
  src/engine.cpp
)
target_include_directories(umbra_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
