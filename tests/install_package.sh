#!/usr/bin/env bash
# The installed package works from a separate build tree: installs this
# build into a prefix inside it, configures and builds samples/embed against
# that prefix only (find_package(umbra COMPONENTS core io)) and runs it for a
# few ticks; then builds samples/embed/core_only with the core component
# alone and checks that it links none of the io and polygon dependencies.
# Usage: install_package.sh BUILD_DIR SOURCE_DIR GENERATOR CXX_COMPILER
set -euo pipefail
build=$1 src=$2 generator=$3 cxx=$4
work=$build/install-test
rm -rf "$work"
cmake --install "$build" --prefix "$work/prefix" >"$work.log" 2>&1 || { cat "$work.log"; exit 1; }
test -f "$work/prefix/lib/cmake/umbra/umbraConfig.cmake"
test -f "$work/prefix/include/umbra/engine.hpp"
test -f "$work/prefix/include/umbra/replay.hpp"
test -f "$work/prefix/include/umbra/polygon_occlusion.hpp"
test -f "$work/prefix/include/umbra/kernels/visibility.hpp"
cmake -S "$src/samples/embed" -B "$work/build" -G "$generator" -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release >>"$work.log" 2>&1 || { cat "$work.log"; exit 1; }
# The package must come from the prefix, not from the build tree.
grep -q "^umbra_DIR:PATH=$work/prefix/lib/cmake/umbra$" "$work/build/CMakeCache.txt" || {
  echo "umbra_DIR is not the installed package:"; grep umbra_DIR "$work/build/CMakeCache.txt"; exit 1; }
cmake --build "$work/build" >>"$work.log" 2>&1 || { cat "$work.log"; exit 1; }
"$work/build/embed_loop" --steps 5 --obstacles 4 --trajectories 6
# Core only: configure (its CMakeLists fails if io or polygon targets
# appeared), build, and check the link line of the program.
cmake -S "$src/samples/embed/core_only" -B "$work/core" -G "$generator" -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release >>"$work.log" 2>&1 || { cat "$work.log"; exit 1; }
cmake --build "$work/core" >>"$work.log" 2>&1 || { cat "$work.log"; exit 1; }
link=$(cd "$work/core" && if [ -f build.ninja ]; then ninja -t commands core_only | tail -1; else cat CMakeFiles/core_only.dir/link.txt; fi)
for lib in geos octomap pugixml yaml-cpp proj umbra_io umbra_polygon; do
  if grep -q "$lib" <<<"$link"; then echo "core-only program links $lib: $link"; exit 1; fi
done
grep -q "libumbra_core.a" <<<"$link" || { echo "core-only program does not link umbra_core: $link"; exit 1; }
"$work/core/core_only" | tail -1
echo "install_package: embed_loop (core + io) and core_only (core alone) built against the installed package"
