# samples/embed: the embedding example (docs/api.md). Built by the main build
# (build/embed_loop) and, on its own, against an installed umbra, as the
# install test does:
#   cmake -S samples/embed -B /tmp/embed -DCMAKE_PREFIX_PATH=<prefix> && cmake --build /tmp/embed
cmake_minimum_required(VERSION 3.20)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(umbra_embed_sample LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release)
  endif()
  find_package(umbra 0.1 REQUIRED COMPONENTS core io)
endif()
add_executable(embed_loop embed_loop.cpp)
target_link_libraries(embed_loop PRIVATE umbra::core umbra::io)
target_compile_definitions(embed_loop PRIVATE
  UMBRA_EMBED_DEFAULT_SCENARIO="${CMAKE_CURRENT_SOURCE_DIR}/../scenarios/umbra_t_junction.xml")
if(TARGET umbra_options)  # inside umbra's build: its warnings, and build/embed_loop
  target_link_libraries(embed_loop PRIVATE umbra_options)
  set_target_properties(embed_loop PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endif()
