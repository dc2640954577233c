#!/usr/bin/env bash
# Fault tests of the umbra program (docs/reliability.md): unusable input is
# exit 2 with "error: FILE[:LINE]: what", quickly and without running out of
# memory; usable but odd input (an ego far outside the map) is exit 0.
set -u
umbra=$1; src=$2
fail=0
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
out=$tmp/out
# check RC PATTERN CMD...: exit code RC within 60 s, stderr/stdout matching PATTERN.
check() {
  local want=$1 pat=$2; shift 2
  timeout 60 "$@" >"$out" 2>&1; local rc=$?
  if [ "$rc" != "$want" ]; then echo "FAIL (rc $rc, want $want): $*"; cat "$out"; fail=1; return; fi
  grep -q -- "$pat" "$out" || { echo "FAIL (no '$pat'): $*"; cat "$out"; fail=1; }
}
printf 'max_columns: 1000000\n' > "$tmp/cols.yaml"
# Memory: a resolution that needs ~1e11 cells must be refused before any big
# allocation; 2 GB of address space is far more than the refusal needs (ASan
# and TSan builds reserve terabytes of it, so the limit is for normal builds).
if ! ldd "$umbra" 2>/dev/null | grep -q 'libasan\|libtsan'; then
  check 2 "max_cells" bash -c 'ulimit -v 2000000; exec "$0" run --resolution 0.0001 --config "$1" --steps 1' "$umbra" "$tmp/cols.yaml"
else
  check 2 "max_cells" "$umbra" run --resolution 0.0001 --config "$tmp/cols.yaml" --steps 1
fi
# (Without the wider column budget the columns budget is what refuses it.)
check 2 "beyond the budget of 512" "$umbra" run --resolution 0.0001 --steps 1
check 2 "angular bins" "$umbra" run --sensor-range 1e8 --steps 1
check 2 "threads must be in" "$umbra" run --threads 100000 --steps 1
# Not files: a directory, a FIFO (must not block), a device.
mkfifo "$tmp/pipe.xml"
check 2 "not a regular file" "$umbra" run "$tmp"
check 2 "not a regular file" "$umbra" run "$tmp/pipe.xml"
check 2 "not a regular file" "$umbra" validate /dev/null
check 2 "not a regular file" "$umbra" run --ego "$tmp/pipe.xml"
check 2 "not a regular file" "$umbra" run --config "$tmp/pipe.xml"
# NaN and inf in ego states and obstacle states.
printf 'step,x,y,orientation,velocity\n0,1,2,0,3\n1,inf,2,0,3\n' > "$tmp/inf.csv"
check 2 "inf.csv:3: 'x' is not" "$umbra" run --ego "$tmp/inf.csv"
printf 'step,x,y,orientation,velocity\n0,1,2,0,1e999\n' > "$tmp/big.csv"
check 2 "big.csv:2: 'velocity'" "$umbra" run --ego "$tmp/big.csv"
printf 'step,x,y,orientation,velocity\n' > "$tmp/norows.csv"
check 2 "no rows" "$umbra" run --ego "$tmp/norows.csv"
check 2 "obstacle_position_nan.xml:37: x coordinate \"nan\" is not a finite number" \
  "$umbra" run "$src/tests/data/bad/obstacle_position_nan.xml"
# An ego 1000 km away from the map: runs, sees nothing, finite numbers.
printf 'step,x,y,orientation,velocity\n0,1e6,1e6,0,3\n1,1000000.3,1e6,0,3\n' > "$tmp/far.csv"
check 0 "2 steps" "$umbra" run --ego "$tmp/far.csv" --out "$tmp/far"
awk -F, 'NR > 1 && ($7 != "0.000" || $8 != "0.000") { bad = 1 } END { exit bad }' "$tmp/far/steps.csv" \
  || { echo "FAIL: far ego sees something"; cat "$tmp/far/steps.csv"; fail=1; }
grep -qi 'nan\|inf' "$tmp/far/steps.csv" && { echo "FAIL: non-finite output"; fail=1; }
# Configuration values NaN / out of range.
printf 'sensor_fov_deg: .nan\n' > "$tmp/nan.yaml"; check 2 "sensor_fov_deg" "$umbra" run --config "$tmp/nan.yaml"
printf 'max_cells: 0\n' > "$tmp/zero.yaml"; check 2 "max_cells" "$umbra" run --config "$tmp/zero.yaml"
printf '[a, b]: 1\n' > "$tmp/key.yaml"; check 2 "key.yaml:1:" "$umbra" run --config "$tmp/key.yaml"
# A lanelet 5e7 m long: refused, not 1e8 frame points.
check 2 "beyond the limit of 10000" "$umbra" run "$src/tests/data/bad/lanelet_too_long.xml"
# Truncated OctoMap.
printf '# Octomap OcTree binary file\nid OcTree\nsize 1000000\nres 0.1\ndata\n\x01' > "$tmp/cut.bt"
timeout 60 "$umbra" run --occluder-map "$tmp/cut.bt" --steps 1 >"$out" 2>&1; rc=$?
[ $rc = 0 ] || [ $rc = 2 ] || { echo "FAIL (rc $rc): truncated octomap"; cat "$out"; fail=1; }
# Outputs: an output directory that cannot be made, and a full disk (a file
# size limit of 4 KiB): a clear error, exit 2, and no file that looks complete
# (each is written under a temporary name and renamed when done).
touch "$tmp/afile"
check 2 "error: $tmp/afile/sub: cannot create the output directory" "$umbra" run --steps 2 --out "$tmp/afile/sub"
check 2 "error: $tmp/afile/d: cannot create the output directory" "$umbra" drive --steps 2 --out "$tmp/afile/d"
mkdir -p "$tmp/full"
(ulimit -f 4; exec timeout 60 "$umbra" run --steps 120 --out "$tmp/full") >"$out" 2>&1; rc=$?
[ $rc = 2 ] || { echo "FAIL (rc $rc, want 2): run with a full disk"; cat "$out"; fail=1; }
grep -q "error: $tmp/full/steps.csv: cannot write the file" "$out" || { echo "FAIL: full disk message"; cat "$out"; fail=1; }
[ -z "$(ls -A "$tmp/full")" ] || { echo "FAIL: a full disk left files behind:"; ls -la "$tmp/full"; fail=1; }
mkdir -p "$tmp/full2"
(ulimit -f 2; exec timeout 60 "$umbra" drive --steps 40 --out "$tmp/full2") >"$out" 2>&1; rc=$?
[ $rc = 2 ] || { echo "FAIL (rc $rc, want 2): drive with a full disk"; cat "$out"; fail=1; }
[ ! -e "$tmp/full2/summary.json" ] && [ ! -e "$tmp/full2/steps.csv" ] || { echo "FAIL: drive left a partial file"; ls -la "$tmp/full2"; fail=1; }
exit $fail
