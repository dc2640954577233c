# Compile options shared by every umbra target.
add_library(umbra_options INTERFACE)
target_compile_options(umbra_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(umbra_options INTERFACE -Wno-maybe-uninitialized
                         # GCC 12 reports false overlaps in std::string concatenation.
                         -Wno-restrict)
endif()
if(UMBRA_NATIVE)
  target_compile_options(umbra_options INTERFACE -march=native)
endif()
if(UMBRA_SANITIZE STREQUAL "thread")
  target_compile_options(umbra_options INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(umbra_options INTERFACE -fsanitize=thread)
elseif(UMBRA_SANITIZE STREQUAL "address" OR UMBRA_SANITIZE)
  target_compile_options(umbra_options INTERFACE -fsanitize=address,undefined
                         -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(umbra_options INTERFACE -fsanitize=address,undefined)
endif()
# Sanitizer and fuzz builds also check the kernels' stated preconditions
# where a violation would not show otherwise (kernels/reach.cpp).
if(UMBRA_SANITIZE OR UMBRA_FUZZ)
  target_compile_definitions(umbra_options INTERFACE UMBRA_CHECK_PRECONDITIONS)
endif()
if(UMBRA_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "UMBRA_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Every umbra library gets coverage instrumentation and the sanitizers;
  # fuzz/ links libFuzzer's main into each target.
  target_compile_options(umbra_options INTERFACE -fsanitize=fuzzer-no-link,address,undefined
                         -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(umbra_options INTERFACE -fsanitize=address,undefined)
endif()
