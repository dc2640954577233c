#!/usr/bin/env bash
# Issue #13's step measure for two builds of umbra_bench, interleaved (old,
# new, old, ...): per paper scenario the medians of the engine's own p50
# step time (counter p50_us) for the disc and the along-s model at 0.25 m on
# one thread, and their ratio. Usage:
#   bench/compare_steps.sh OLD/build/bench/umbra_bench build/bench/umbra_bench [ROUNDS]
set -euo pipefail
old=$1 new=$2 rounds=${3:-3}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
for r in $(seq "$rounds"); do
  for which in old new; do
    bin=$old; [ "$which" = new ] && bin=$new
    "$bin" --benchmark_filter='EngineStep(AlongS)?/.*/threads:1$' --benchmark_min_time=0.3 \
      --benchmark_out="$tmp/$which-$r.json" --benchmark_out_format=json >/dev/null 2>&1
  done
done
python3 - "$tmp" <<'PY'
import glob, json, os, statistics, sys
d = {}
for path in glob.glob(os.path.join(sys.argv[1], "*.json")):
    which = os.path.basename(path).split("-")[0]
    for b in json.load(open(path))["benchmarks"]:
        model = "along" if "AlongS" in b["name"] else "disc"
        d.setdefault((which, b["name"].split("/")[1], model), []).append(b["p50_us"])
scenarios = sorted({k[1] for k in d}, key=lambda s: (s != "T-Junction-left-turn", s))
print("| scenario | old: disc / along-s p50 (µs) | old ratio | new: disc / along-s p50 (µs) | new ratio |")
print("|---|---|---|---|---|")
for sc in scenarios:
    row = [sc]
    for which in ("old", "new"):
        disc = statistics.median(d[(which, sc, "disc")]); along = statistics.median(d[(which, sc, "along")])
        row += [f"{disc:.1f} / {along:.1f}", f"{disc / along:.2f}"]
    print("| " + " | ".join(row) + " |")
PY
