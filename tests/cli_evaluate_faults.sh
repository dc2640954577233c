#!/usr/bin/env bash
# umbra evaluate and drive under faults (docs/reproduction.md, "Whole scenario
# sets"): broken, truncated and huge files mixed into a set are each reported
# (file, place, what) while every good file's row equals its row from a run
# without them, in bounded memory; an --out that cannot be created and a full
# disk (a file size limit) are exit 2 with a clear error and leave no
# evaluate.csv / summary.json / steps.csv; drive with 1 and 2 threads writes
# the same steps.csv. Skips (77) without the shared scenarios.
set -u
umbra=$1; shared=$2
S=$shared/scenarios
[ -d "$S" ] || { echo "no shared scenarios at $S"; exit 77; }
fail=0
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
A=$S/OcclusionAwareMotionPlanning/T-Junction-left-turn.xml
B=$S/Frenetix-Occlusion/scenario1.xml
steps=20
mkdir -p "$tmp/set"
ln -s "$A" "$tmp/set/a.xml"
ln -s "$B" "$tmp/set/b.xml"
# The good files alone, given as the paths the directory listing yields.
/usr/bin/time -f "%M" -o "$tmp/rss_good.txt" "$umbra" evaluate "$tmp/set/a.xml" "$tmp/set/b.xml" \
  --mode ours,baseline --steps $steps --jobs 2 \
  --out "$tmp/good" > "$tmp/good.txt" 2>&1 || { echo "FAIL: good set"; cat "$tmp/good.txt"; fail=1; }
# Bad files generated here: half of A (cut mid-element), binary garbage, a
# file beyond the reader's 256 MiB limit (sparse: no disk used), a document
# that is never closed.
head -c "$(( $(stat -L -c %s "$A") / 2 ))" "$A" > "$tmp/set/c_truncated.xml"
for i in $(seq 200); do printf '\x89PNG\x00\xff\xfe junk %d\n' "$i"; done > "$tmp/set/d_garbage.xml"
truncate -s 1G "$tmp/set/e_huge.xml"
printf '<?xml version="1.0"?>\n<commonRoad>\n' > "$tmp/set/f_unclosed.xml"
/usr/bin/time -f "%M" -o "$tmp/rss.txt" "$umbra" evaluate "$tmp/set" --mode ours,baseline --steps $steps --jobs 2 \
  --out "$tmp/mixed" > "$tmp/mixed.txt" 2>&1
rc=$?
[ $rc = 0 ] || { echo "FAIL: mixed set exit $rc (docs: 0 when the table is written)"; cat "$tmp/mixed.txt"; fail=1; }
# Memory: the 1 GiB file is neither read whole (for the copy check) nor
# parsed; the reader stops at its limit. The bad files may add at most
# 512 MB to the good files' peak, half the huge file (relative, so that a
# sanitizer build's shadow memory does not count against it).
rss_kb=$(cat "$tmp/rss.txt" 2>/dev/null || echo 0)
good_kb=$(cat "$tmp/rss_good.txt" 2>/dev/null || echo 0)
extra_limit_kb=512000
[ "$rss_kb" -gt 0 ] && [ "$good_kb" -gt 0 ] && [ "$rss_kb" -lt $((good_kb + extra_limit_kb)) ] \
  || { echo "FAIL: max RSS ${rss_kb} kB, good files alone ${good_kb} kB"; fail=1; }
echo "max RSS of the mixed set: ${rss_kb} kB (good files alone: ${good_kb} kB)"
# Every good row present and equal (the timing columns aside).
for f in a b; do
  want=$(grep "^$tmp/set/$f.xml," "$tmp/good/evaluate.csv" | cut -d, -f1-7)
  got=$(grep "^$tmp/set/$f.xml," "$tmp/mixed/evaluate.csv" | cut -d, -f1-7)
  [ -n "$want" ] && [ "$want" = "$got" ] || { echo "FAIL: $f.xml's rows differ"; echo "$want"; echo "$got"; fail=1; }
done
# Each bad file reported: its row says refused with file, place and what.
check_bad() {
  local f=$1 pat=$2
  grep -q "^$tmp/set/$f,ours,refused,.*$pat" "$tmp/mixed/evaluate.csv" \
    || { echo "FAIL: $f not refused with '$pat'"; cat "$tmp/mixed/evaluate.csv"; fail=1; }
  grep -q "refused $tmp/set/$f (ours): .*$pat" "$tmp/mixed.txt" || { echo "FAIL: $f not reported"; cat "$tmp/mixed.txt"; fail=1; }
}
check_bad c_truncated.xml "c_truncated.xml:[0-9][0-9]*: "
check_bad d_garbage.xml "d_garbage.xml:[0-9][0-9]*: "
check_bad e_huge.xml "e_huge.xml: file is more than 268435456 bytes, beyond the limit"
check_bad f_unclosed.xml "f_unclosed.xml:[0-9][0-9]*: "
# 6 files x 2 modes.
[ "$(tail -n +2 "$tmp/mixed/evaluate.csv" | wc -l)" = 12 ] || { echo "FAIL: rows"; cat "$tmp/mixed/evaluate.csv"; fail=1; }
python3 - "$tmp/mixed/summary.json" <<'PY' || fail=1
import json, sys
s = json.load(open(sys.argv[1]))["modes"]["ours"]
assert s["scenarios"] == 6 and s["outcomes"]["refused"] == 4, s
PY

# no_output CMD... : exit 2 with "error: ", no evaluate.csv, summary.json or
# steps.csv under $tmp/o (nor temporary files left beside them).
no_output() {
  local want=$1; shift
  # Through a pipe: under the file size limit the messages could not be
  # written to a file either.
  "$@" 2>&1 | cat > "$tmp/o.txt"; local rc=${PIPESTATUS[0]}
  [ $rc = 2 ] || { echo "FAIL (exit $rc, want 2): $*"; cat "$tmp/o.txt"; fail=1; }
  grep -q "^error: .*$want" "$tmp/o.txt" || { echo "FAIL (no 'error: ...$want'): $*"; cat "$tmp/o.txt"; fail=1; }
  local left; left=$(find "$tmp/o" -type f ! -name file.txt 2>/dev/null)
  [ -z "$left" ] || { echo "FAIL: files left: $left"; fail=1; }
}
# --out below a regular file: cannot be created, even by root.
mkdir -p "$tmp/o"; : > "$tmp/o/file.txt"
no_output "file.txt/sub: cannot create the output directory" \
  "$umbra" evaluate "$tmp/set/a.xml" --steps 5 --out "$tmp/o/file.txt/sub"
no_output "file.txt/sub: cannot create the output directory" \
  "$umbra" drive "$A" --steps 5 --out "$tmp/o/file.txt/sub"
rm -f "$tmp/o/file.txt"
# A full disk: writes beyond a file size limit fail with EFBIG (SIGXFSZ
# ignored, as a full disk's ENOSPC: the write fails, the process lives on).
# The limit is per file, so the outputs start empty and fail at once.
full() { bash -c 'trap "" XFSZ; ulimit -f 0; exec "$@"' full "$@"; }
no_output "evaluate.csv: cannot write the file: File too large" \
  full "$umbra" evaluate "$tmp/set/a.xml" --steps 5 --out "$tmp/o/eval"
no_output "steps.csv: cannot write the file: File too large" \
  full "$umbra" drive "$A" --steps 5 --out "$tmp/o/drive"
# A read-only file system, where mounting works (root with CAP_SYS_ADMIN).
mkdir -p "$tmp/ro"
if mount -t tmpfs -o ro,size=1m tmpfs "$tmp/ro" 2>/dev/null; then
  no_output "cannot create the output directory" "$umbra" evaluate "$tmp/set/a.xml" --steps 5 --out "$tmp/ro/eval"
  umount "$tmp/ro"
else
  echo "note: cannot mount a read-only tmpfs here; that case is not run"
fi

# The closed loop does not depend on the thread count: steps.csv alike but
# for the measured time (step_us).
for t in 1 2; do
  "$umbra" drive "$A" --steps 40 --threads $t --out "$tmp/t$t" > /dev/null 2>&1 || { echo "FAIL: drive --threads $t"; fail=1; }
done
col=$(head -1 "$tmp/t1/steps.csv" | tr , '\n' | grep -n '^step_us$' | cut -d: -f1)
[ -n "$col" ] || { echo "FAIL: no step_us column"; fail=1; }
[ "$(wc -l < "$tmp/t1/steps.csv")" -gt 10 ] || { echo "FAIL: too few steps"; fail=1; }
cmp -s <(cut -d, -f"$col" --complement "$tmp/t1/steps.csv") <(cut -d, -f"$col" --complement "$tmp/t2/steps.csv") \
  || { echo "FAIL: steps.csv differs between 1 and 2 threads"; diff "$tmp/t1/steps.csv" "$tmp/t2/steps.csv" | head; fail=1; }
exit $fail
