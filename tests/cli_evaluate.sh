#!/usr/bin/env bash
# umbra evaluate: the same table whatever --jobs, a bad file reported as
# refused while the others are still evaluated, copies and files without a
# planning problem skipped. Skips (77) without the shared scenarios.
set -u
umbra=$1; shared=$2
S=$shared/scenarios
[ -d "$S" ] || { echo "no shared scenarios at $S"; exit 77; }
fail=0
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/set/sub"
# Links, not copies: the set is the shared files themselves.
ln -s "$S/OcclusionAwareMotionPlanning/T-Junction-left-turn.xml" "$tmp/set/a.xml"
ln -s "$S/Frenetix-Occlusion/scenario1.xml" "$tmp/set/sub/b.xml"
ln -s "$S/OcclusionAwareMotionPlanning/T-Junction-left-turn.xml" "$tmp/set/sub/copy.xml"
printf '<commonRoad><lanelet id="1">\n' > "$tmp/set/bad.xml"
printf '<?xml version="1.0"?>\n<commonRoad commonRoadVersion="2020a" timeStepSize="0.1"></commonRoad>\n' > "$tmp/set/empty.xml"
for j in 1 2; do
  "$umbra" evaluate "$tmp/set" --mode ours,baseline --steps 30 --jobs $j --out "$tmp/j$j" > "$tmp/j$j.txt" 2>&1
  rc=$?
  [ $rc = 0 ] || { echo "FAIL: evaluate --jobs $j exit $rc"; cat "$tmp/j$j.txt"; fail=1; }
done
# Identical apart from the timing columns.
[ "$(cut -d, -f1-7 "$tmp/j1/evaluate.csv")" = "$(cut -d, -f1-7 "$tmp/j2/evaluate.csv")" ] || {
  echo "FAIL: --jobs 1 and --jobs 2 differ"; diff "$tmp/j1/evaluate.csv" "$tmp/j2/evaluate.csv"; fail=1; }
head -1 "$tmp/j1/evaluate.csv" | grep -q "^scenario,mode,outcome,reason,steps,min_velocity_mps,time_to_goal_s,planning_us_p50,planning_us_p99,planning_us_max$" || { echo "FAIL: evaluate.csv header"; fail=1; }
# 3 scenarios (a, bad, b) x 2 modes; the copy and the empty file skipped.
[ "$(tail -n +2 "$tmp/j1/evaluate.csv" | wc -l)" = 6 ] || { echo "FAIL: rows"; cat "$tmp/j1/evaluate.csv"; fail=1; }
grep -q "bad.xml,ours,refused,.*bad.xml:" "$tmp/j1/evaluate.csv" || { echo "FAIL: bad file not refused with its reason"; cat "$tmp/j1/evaluate.csv"; fail=1; }
[ "$(grep -c "a.xml,\|b.xml," "$tmp/j1/evaluate.csv")" = 4 ] || { echo "FAIL: good files not evaluated"; fail=1; }
grep -q "skipped .*copy.xml: same content as .*a.xml" "$tmp/j1.txt" || { echo "FAIL: copy not skipped"; cat "$tmp/j1.txt"; fail=1; }
grep -q "skipped .*empty.xml: no planning problem" "$tmp/j1.txt" || { echo "FAIL: empty not skipped"; fail=1; }
python3 - "$tmp/j1/summary.json" <<'PY' || fail=1
import json, sys
j = json.load(open(sys.argv[1]))
for m in ("ours", "baseline"):
    s = j["modes"][m]
    assert s["scenarios"] == 3, s
    assert sum(s["outcomes"].values()) == 3 and s["outcomes"]["refused"] == 1, s
    assert 0 <= s["success_rate"] <= 1
assert len(j["skipped"]) == 2, j["skipped"]
PY
"$umbra" evaluate "$tmp/set/a.xml" --steps 5 --plots --out "$tmp/p" > /dev/null 2>&1 || { echo "FAIL: --plots"; fail=1; }
[ -s "$tmp/p/success_rate.png" ] && [ -s "$tmp/p/latency.png" ] || { echo "FAIL: plots missing"; fail=1; }
# --goal-weight reaches every drive: without the goal term the baseline
# creeps into the crossing pedestrian of this file; with it, it is through first.
P=$S/extra/OSC_PedestrianCollision-1_1_T-1.xml
for w in 0 default; do
  args=(); [ $w = default ] || args=(--goal-weight $w)
  "$umbra" evaluate "$P" --mode baseline "${args[@]}" --out "$tmp/w$w" > /dev/null 2>&1 || { echo "FAIL: --goal-weight $w"; fail=1; }
done
grep -q ",baseline,ego_fault," "$tmp/w0/evaluate.csv" || { echo "FAIL: --goal-weight 0 not ego_fault"; cat "$tmp/w0/evaluate.csv"; fail=1; }
grep -q ",baseline,goal," "$tmp/wdefault/evaluate.csv" || { echo "FAIL: default goal weight not goal"; cat "$tmp/wdefault/evaluate.csv"; fail=1; }
"$umbra" evaluate "$P" --goal-weight -1 > /dev/null 2>&1; [ $? = 1 ] || { echo "FAIL: negative goal weight is not exit 1"; fail=1; }
"$umbra" evaluate /nonexistent > /dev/null 2>&1; [ $? = 2 ] || { echo "FAIL: missing input is not exit 2"; fail=1; }
"$umbra" evaluate "$tmp/set" --mode fastest > /dev/null 2>&1; [ $? = 1 ] || { echo "FAIL: bad mode is not exit 1"; fail=1; }
exit $fail
