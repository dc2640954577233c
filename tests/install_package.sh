#!/usr/bin/env bash
# The installed package works from a separate build tree: installs this
# build into a prefix inside it, configures and builds samples/embed against
# that prefix only (find_package(umbra)), and runs it for a few ticks.
# Usage: install_package.sh BUILD_DIR SOURCE_DIR GENERATOR CXX_COMPILER
set -euo pipefail
build=$1 src=$2 generator=$3 cxx=$4
work=$build/install-test
rm -rf "$work"
cmake --install "$build" --prefix "$work/prefix" >"$work.log" 2>&1 || { cat "$work.log"; exit 1; }
test -f "$work/prefix/lib/cmake/umbra/umbraConfig.cmake"
test -f "$work/prefix/include/umbra/engine.hpp"
test -f "$work/prefix/include/umbra/kernels/visibility.hpp"
cmake -S "$src/samples/embed" -B "$work/build" -G "$generator" -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release >>"$work.log" 2>&1 || { cat "$work.log"; exit 1; }
# The package must come from the prefix, not from the build tree.
grep -q "^umbra_DIR:PATH=$work/prefix/lib/cmake/umbra$" "$work/build/CMakeCache.txt" || {
  echo "umbra_DIR is not the installed package:"; grep umbra_DIR "$work/build/CMakeCache.txt"; exit 1; }
cmake --build "$work/build" >>"$work.log" 2>&1 || { cat "$work.log"; exit 1; }
"$work/build/embed_loop" --steps 5 --obstacles 4 --trajectories 6
