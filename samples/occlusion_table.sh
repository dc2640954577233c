#!/usr/bin/env bash
# The paper's occluded-area table, reproduced with the grid engine: for each
# evaluation scenario, the summed occluded area in sensor range with tracking
# and without (memoryless), and the reduction. Usage:
#   samples/occlusion_table.sh [UMBRA_BINARY] [SHARED_DIR] [extra umbra run options...]
set -euo pipefail
umbra=${1:-build/umbra}; shared=${2:-../shared}; shift $(( $# > 2 ? 2 : $# )) || true
dir="$shared/scenarios/OcclusionAwareMotionPlanning/evaluation_occlusion_tracking"
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
printf "| scenario | steps | sum A_o tracked (m2) | sum A_o memoryless (m2) | reduction |\n|---|---|---|---|---|\n"
for f in "$dir"/*.xml; do
  name=$(basename "$f" .xml)
  "$umbra" run "$f" --out "$tmp/$name" "$@" >/dev/null
  awk -F, -v n="$name" 'NR>1 {t+=$8; m+=$12; s++} END {printf "| %s | %d | %.1f | %.1f | %.2f %% |\n", n, s, t, m, 100*(1-t/m)}' "$tmp/$name/steps.csv"
done
