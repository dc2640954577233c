#!/usr/bin/env bash
# Two builds of umbra_bench in one run, interleaved (old, new, old, new, ...)
# so that the machine's noise falls on both alike: prints per benchmark the
# median real time of each and the ratio new/old (below 1: new is faster).
# Usage: bench/compare_builds.sh OLD_BENCH NEW_BENCH [FILTER] [ROUNDS]
#   bench/compare_builds.sh ../old/build/bench/umbra_bench build/bench/umbra_bench \
#     'VisibilityCells|DepthAddSegment|DilateForward|EngineStep/.*threads:1|Assess/N:1000/M:30/T:30/threads:1' 5
set -euo pipefail
old=$1 new=$2 filter=${3:-.} rounds=${4:-5}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
for r in $(seq "$rounds"); do
  for which in old new; do
    bin=$old; [ "$which" = new ] && bin=$new
    "$bin" --benchmark_filter="$filter" --benchmark_min_time=0.2 --benchmark_out="$tmp/$which-$r.json" \
      --benchmark_out_format=json >/dev/null 2>&1
  done
done
python3 - "$tmp" <<'PY'
import glob, json, os, statistics, sys
t, unit = {}, {}
for path in sorted(glob.glob(os.path.join(sys.argv[1], "*.json"))):
    which = os.path.basename(path).split("-")[0]
    for b in json.load(open(path))["benchmarks"]:
        if b.get("run_type", "iteration") != "iteration" or b.get("error_occurred"): continue
        t.setdefault(b["name"], {}).setdefault(which, []).append(b["real_time"])
        unit[b["name"]] = b["time_unit"]
print("| benchmark | old (median) | new (median) | new/old |")
print("|---|---|---|---|")
for name, d in t.items():
    if "old" not in d or "new" not in d: continue
    o, n = statistics.median(d["old"]), statistics.median(d["new"])
    print(f"| `{name}` | {o:.4g} {unit[name]} | {n:.4g} {unit[name]} | {n / o:.3f} |")
PY
