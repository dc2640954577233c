#!/usr/bin/env bash
# Writes every output that a behaviour-preserving change must leave as it is,
# with the timing columns removed, into OUT_DIR: `umbra run` (steps.csv,
# summary.json) on the paper's scenarios for both variants, `umbra compare`'s
# areas, `umbra reproduce`'s modes.csv and rmax.csv, and `umbra drive` on the
# bundled scenario. Usage (docs/design.md, "Refactoring"):
#   tests/output_digest.sh OLD/build/umbra /tmp/before
#   tests/output_digest.sh build/umbra /tmp/after
#   diff -r /tmp/before /tmp/after && echo identical
set -euo pipefail
umbra=$1; out=$2; shared=${3:-$(dirname "$0")/../../shared}
sc="$shared/scenarios/OcclusionAwareMotionPlanning"
files=("$sc"/evaluation_occlusion_tracking/*.xml "$sc/T-Junction-left-turn.xml")
rm -rf "$out"; mkdir -p "$out"; tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
# Drops the columns whose header names a time (step_us, safety_us, ...).
strip_csv() { awk -F, 'NR==1 {for (i=1;i<=NF;i++) keep[i]=($i !~ /_us(_|$)|^speed_ratio$/)}
  {s=""; for (i=1;i<=NF;i++) if (keep[i]) s=s (s==""?"":",") $i; print s}' "$1"; }
strip_json() { grep -v '_us_\|"scenario"' "$1"; }
for f in "${files[@]}"; do
  n=$(basename "$f" .xml)
  for v in grid polygon; do
    "$umbra" run "$f" --variant "$v" --out "$tmp/$n-$v" >/dev/null
    strip_csv "$tmp/$n-$v/steps.csv" > "$out/run-$n-$v.csv"
    strip_json "$tmp/$n-$v/summary.json" > "$out/run-$n-$v.json"
  done
done
"$umbra" run --out "$tmp/default" >/dev/null
strip_csv "$tmp/default/steps.csv" > "$out/run-default.csv"
"$umbra" compare "${files[@]}" --out "$tmp/compare" >/dev/null
strip_csv "$tmp/compare/compare.csv" | sed 's#^[^,]*/##' > "$out/compare.csv"
"$umbra" reproduce --out "$tmp/repro" >/dev/null
strip_csv "$tmp/repro/modes.csv" > "$out/modes.csv"
strip_csv "$tmp/repro/rmax.csv" > "$out/rmax.csv"
"$umbra" drive --out "$tmp/drive" >/dev/null || true
strip_csv "$tmp/drive/steps.csv" > "$out/drive-default.csv"
strip_json "$tmp/drive/summary.json" > "$out/drive-default.json"
ls "$out" | wc -l
