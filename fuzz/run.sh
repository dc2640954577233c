#!/usr/bin/env bash
# Bounded libFuzzer run of every target in fuzz/.
#   bash fuzz/run.sh BUILD_DIR SECONDS_PER_TARGET [SHARED_DIR]
# Seeds: the shipped scenarios (samples/scenarios), the reader's corpora
# (tests/data), fuzz/seeds/, and SHARED_DIR/scenarios and maps/lanelet2 when they exist (read in
# place: libFuzzer writes new inputs only into BUILD_DIR/fuzz-corpus/TARGET).
# Crash reproducers go to BUILD_DIR/fuzz-artifacts/. Prints executions per
# target; exits non-zero when any target finds a crash, leak, timeout or OOM.
set -uo pipefail
src=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=$(cd "$1" && pwd); secs=$2; shared=${3:-$src/../shared}
art="$build/fuzz-artifacts"; mkdir -p "$art"
status=0
# UMBRA_FUZZ_ONLY="a b": only those targets (fuzz/campaign.sh splits them).
run() {
  local name=$1; shift
  if [ -n "${UMBRA_FUZZ_ONLY:-}" ] && [[ " $UMBRA_FUZZ_ONLY " != *" $name "* ]]; then return; fi
  local corpus="$build/fuzz-corpus/$name"; mkdir -p "$corpus"
  local seeds=()
  for d in "$@"; do [ -e "$d" ] && seeds+=("$d"); done
  local log="$build/fuzz-$name.log"
  # -timeout: one input taking 10 s is a hang; -rss_limit_mb: an input that
  # makes the process grow past 2 GB is an out-of-memory bug.
  "$build/fuzz/fuzz_$name" "$corpus" "${seeds[@]}" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 \
      -max_len=65536 -print_final_stats=1 -artifact_prefix="$art/$name-" $extra >"$log" 2>&1
  local rc=$?
  local execs; execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$')
  local cov; cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1)
  printf 'fuzz %-14s %8s executions in %ss, %s, exit %d\n' "$name" "${execs:-?}" "$secs" "${cov:-cov: ?}" "$rc"
  if [ $rc -ne 0 ]; then status=1; tail -40 "$log"; fi
}
extra="-dict=$src/fuzz/commonroad.dict"
run commonroad "$src/samples/scenarios" "$src/tests/data/bad" "$src/tests/data/lenient" "$shared/scenarios"
run export "$src/samples/scenarios" "$src/tests/data/lenient"
extra=""
# Seeds: a small hand-made map (fuzz/seeds/lanelet2; its first byte, '<',
# picks a projection as every input's does) and the shared maps, whose
# first 64 KiB libFuzzer keeps.
run lanelet2 "$src/fuzz/seeds/lanelet2" "$shared/maps/lanelet2"
run ego_csv "$src/fuzz/seeds/ego_csv"
run obstacle_csv "$src/fuzz/seeds/obstacle_csv"
run config "$src/fuzz/seeds/config"
run engine_step
run pgm "$src/fuzz/seeds/pgm"
run pcd "$src/fuzz/seeds/pcd"
exit $status
