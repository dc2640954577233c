# Compile options shared by every umbra target.
add_library(umbra_options INTERFACE)
target_compile_options(umbra_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wno-maybe-uninitialized
                       # GCC 12 reports false overlaps in std::string concatenation.
                       -Wno-restrict)
if(UMBRA_NATIVE)
  target_compile_options(umbra_options INTERFACE -march=native)
endif()
if(UMBRA_SANITIZE)
  target_compile_options(umbra_options INTERFACE -fsanitize=address,undefined
                         -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(umbra_options INTERFACE -fsanitize=address,undefined)
endif()
