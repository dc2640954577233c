#!/usr/bin/env bash
# A long fuzzing campaign over every target (docs/reliability.md, "Fuzzing"):
# the targets in two halves run side by side (one per core), each target for
# SECONDS, seeded as fuzz/run.sh seeds them; the corpora grow in
# BUILD_DIR/fuzz-corpus/ and carry over to the next campaign. Prints a
# Markdown table of executions, executions per second and corpus size per
# target, and the total; exits non-zero if any target found a crash.
#   cmake -S . -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DUMBRA_FUZZ=ON \
#         -DUMBRA_BUILD_TESTS=OFF -DUMBRA_BUILD_BENCH=OFF
#   cmake --build build-fuzz -j2 --target fuzz_commonroad fuzz_lanelet2 fuzz_ego_csv \
#         fuzz_obstacle_csv fuzz_config fuzz_engine_step fuzz_export fuzz_pgm fuzz_pcd
#   bash fuzz/campaign.sh build-fuzz 600
set -uo pipefail
src=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=$(cd "$1" && pwd); secs=$2; shared=${3:-$src/../shared}
UMBRA_FUZZ_ONLY="commonroad lanelet2 config engine_step" bash "$src/fuzz/run.sh" "$build" "$secs" "$shared" > "$build/campaign-a.txt" &
a=$!
UMBRA_FUZZ_ONLY="export ego_csv obstacle_csv pgm pcd" bash "$src/fuzz/run.sh" "$build" "$secs" "$shared" > "$build/campaign-b.txt" &
b=$!
wait $a; ra=$?; wait $b; rb=$?
cat "$build/campaign-a.txt" "$build/campaign-b.txt"
echo
echo "| target | executions | per second | corpus files |"
echo "|---|---|---|---|"
total=0
for t in commonroad lanelet2 export ego_csv obstacle_csv config engine_step pgm pcd; do
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$build/fuzz-$t.log" | grep -o '[0-9]*$')
  files=$(find "$build/fuzz-corpus/$t" -type f | wc -l)
  echo "| $t | ${execs:-0} | $(( ${execs:-0} / secs )) | $files |"
  total=$(( total + ${execs:-0} ))
done
echo "| all | $total | | |"
[ $ra -eq 0 ] && [ $rb -eq 0 ]
