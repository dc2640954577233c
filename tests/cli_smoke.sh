#!/usr/bin/env bash
# The command line as a user meets it: help, version, exit codes.
set -u
umbra=$1; src=$2; shared=$3; required=${4:-0}
fail=0
# Built with UMBRA_REQUIRE_SHARED_DATA (CI): the blocks below that need the
# shared folder must not drop out silently.
if [ "$required" = 1 ] && [ ! -d "$shared/scenarios" ]; then
  echo "FAIL: shared scenarios required (UMBRA_REQUIRE_SHARED_DATA) but not found at $shared/scenarios"; exit 1
fi
check() { local want=$1; shift; "$@" >/tmp/umbra_cli_out 2>&1; local rc=$?; if [ "$rc" != "$want" ]; then echo "FAIL (rc $rc, want $want): $*"; cat /tmp/umbra_cli_out; fail=1; fi; }
check 0 "$umbra" --help
check 0 "$umbra" --version
check 1 "$umbra"
check 1 "$umbra" nosuchcommand
check 0 "$umbra" validate --help
check 2 "$umbra" validate /nonexistent/file.xml
if [ -d "$shared/scenarios" ]; then
  check 0 "$umbra" validate "$shared/scenarios/OcclusionAwareMotionPlanning/T-Junction-left-turn.xml"
  grep -q "lanelets 15: sidewalk 3, urban 12" /tmp/umbra_cli_out || { echo "FAIL: validate summary"; cat /tmp/umbra_cli_out; fail=1; }
fi
"$umbra" validate /nonexistent/file.xml 2>&1 | grep -q "^error: /nonexistent/file.xml: cannot open" || { echo "FAIL: error format"; fail=1; }
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
# umbra run on the bundled default, its files and their columns.
check 0 "$umbra" run --steps 5 --out "$tmp/run" --frames
head -1 "$tmp/run/steps.csv" | grep -q "^step,time_s,ego_x,ego_y,ego_orientation,ego_velocity,visible_area_m2,occluded_area_m2,occluded_area_all_m2,visible_obstacles,step_us" || { echo "FAIL: steps.csv header"; fail=1; }
[ "$(wc -l < "$tmp/run/steps.csv")" = 6 ] || { echo "FAIL: --steps 5 rows"; fail=1; }
for k in scenario variant tracking resolution_m steps sum_occluded_area_m2 sum_occluded_area_all_m2 step_us_p50 step_us_p99 step_us_max; do
  grep -q "\"$k\"" "$tmp/run/summary.json" || { echo "FAIL: summary.json lacks $k"; fail=1; }
done
[ "$(ls "$tmp/run/frames" | wc -l)" = 5 ] && [ -s "$tmp/run/occluded_area.png" ] || { echo "FAIL: frames"; fail=1; }
# The ego path of one run, fed back as a CSV, gives the same areas.
cut -d, -f1,3,4,5,6 "$tmp/run/steps.csv" | sed '1s/.*/step,x,y,orientation,velocity/' > "$tmp/ego.csv"
check 0 "$umbra" run --ego "$tmp/ego.csv" --out "$tmp/run2"
[ "$(cut -d, -f7-9 "$tmp/run/steps.csv")" = "$(cut -d, -f7-9 "$tmp/run2/steps.csv")" ] || { echo "FAIL: --ego csv differs"; fail=1; }
check 0 "$umbra" run --steps 3 --tracking off --update-every 3 --threads 1 --resolution 0.5 --sensor-fov 120
# The polygon variant writes the same files; compare runs both.
check 0 "$umbra" run --variant polygon --steps 4 --out "$tmp/poly" --frames
[ "$(head -1 "$tmp/poly/steps.csv")" = "$(head -1 "$tmp/run/steps.csv")" ] || { echo "FAIL: polygon steps.csv header"; fail=1; }
[ "$(wc -l < "$tmp/poly/steps.csv")" = 5 ] || { echo "FAIL: polygon --steps 4 rows"; fail=1; }
grep -q '"variant": "polygon"' "$tmp/poly/summary.json" || { echo "FAIL: summary.json variant polygon"; fail=1; }
[ "$(ls "$tmp/poly/frames" | wc -l)" = 4 ] || { echo "FAIL: polygon frames"; fail=1; }
check 0 "$umbra" run --variant polygon --steps 2 --sensor-fov 120 --tracking off
check 1 "$umbra" run --variant hexagon
check 0 "$umbra" compare --help
check 1 "$umbra" compare
check 1 "$umbra" compare "$src/samples/scenarios/umbra_t_junction.xml" --resolution 0.5 --sweep 1,0.5
check 2 "$umbra" compare /nonexistent.xml
check 0 "$umbra" compare "$src/samples/scenarios/umbra_t_junction.xml" --steps 3 --sweep 1,0.5 --out "$tmp/cmp"
head -1 "$tmp/cmp/compare.csv" | grep -q "^scenario,resolution_m,steps,grid_sum_occluded_m2,polygon_sum_occluded_m2,occluded_rel_diff,grid_sum_visible_m2,polygon_sum_visible_m2,visible_rel_diff,iou_mean,iou_min,grid_step_us_p50,grid_step_us_p99,polygon_step_us_p50,polygon_step_us_p99,speed_ratio" || { echo "FAIL: compare.csv header"; fail=1; }
[ "$(wc -l < "$tmp/cmp/compare.csv")" = 3 ] && [ -s "$tmp/cmp/sweep_accuracy.png" ] && [ -s "$tmp/cmp/sweep_speed.png" ] || { echo "FAIL: compare outputs"; fail=1; }
# At 0.5 m the visible cells cover the exact visible road closely (IoU column 10).
awk -F, 'NR == 3 && !($10 > 0.97) { exit 1 }' "$tmp/cmp/compare.csv" || { echo "FAIL: compare IoU at 0.5 m"; cat "$tmp/cmp/compare.csv"; fail=1; }
check 0 "$umbra" run --help
check 0 "$umbra" config
"$umbra" config > "$tmp/c.yaml" && check 0 "$umbra" run --steps 2 --config "$tmp/c.yaml"
echo "resolution_mm: 3" > "$tmp/bad.yaml"; check 2 "$umbra" run --config "$tmp/bad.yaml"
grep -q "bad.yaml:1: unknown parameter" /tmp/umbra_cli_out || { echo "FAIL: yaml error message"; cat /tmp/umbra_cli_out; fail=1; }
printf 'step,x,y,orientation,velocity\n0,1,2,nan,3\n' > "$tmp/bad.csv"; check 2 "$umbra" run --ego "$tmp/bad.csv"
grep -q "bad.csv:2:" /tmp/umbra_cli_out || { echo "FAIL: csv error line"; fail=1; }
check 1 "$umbra" run --resolution -1
check 1 "$umbra" run --frames
check 1 "$umbra" run --bogus
check 2 "$umbra" run /nonexistent.xml
check 2 "$umbra" run --occluder-map /nonexistent.bt
check 2 "$umbra" run "$src/tests/data/bad/truncated.xml"
# Warnings of a lenient read reach the user of run too.
if [ -d "$shared/scenarios" ]; then
  check 0 "$umbra" run "$shared/scenarios/extra/ZAM_Urban-3_3_Repair.xml" --steps 2
  grep -q "^warning: .*repeats time step" /tmp/umbra_cli_out || { echo "FAIL: run shows reader warnings"; cat /tmp/umbra_cli_out; fail=1; }
fi
# The safety columns of run, and the closed loop.
head -1 "$tmp/run/steps.csv" | grep -q ",tracked_obstacles,phantoms,max_risk,safety_us$" || { echo "FAIL: run safety columns"; fail=1; }
grep -q '"max_risk": ' "$tmp/run/summary.json" || { echo "FAIL: run summary max_risk"; fail=1; }
check 0 "$umbra" run --steps 3 --safety off --out "$tmp/nosafety"
[ "$(tail -n +2 "$tmp/nosafety/steps.csv" | cut -d, -f14 | sort -u)" = 0 ] || { echo "FAIL: --safety off still spawns phantoms"; fail=1; }
check 1 "$umbra" run --safety maybe
check 0 "$umbra" drive --help
check 0 "$umbra" reproduce --help
check 0 "$umbra" reproduce --steps 12 --out "$tmp/repro"
for f in modes rmax modes_k3 rmax_k3; do
  [ "$(wc -l < "$tmp/repro/$f.csv")" -ge 5 ] || { echo "FAIL: reproduce $f.csv"; fail=1; }
done
grep -q '^frenetix-occlusion,frenetix-occlusion,paper,1,' "$tmp/repro/modes.csv" || { echo "FAIL: reproduce modes"; fail=1; }
grep -q '^ours_k3,ours,paper,3,' "$tmp/repro/modes_k3.csv" || { echo "FAIL: reproduce cadence 3"; fail=1; }
check 1 "$umbra" reproduce --profile lenient
# Without the shared folder reproduce drives the bundled scenario with its own hidden cyclist.
check 0 "$umbra" reproduce "$src/samples/scenarios/umbra_t_junction.xml" --steps 12 --out "$tmp/repro_bundled"
grep -q '^ours,ours,paper,1,0.1,12,' "$tmp/repro_bundled/modes.csv" || { echo "FAIL: reproduce on the bundled scenario"; fail=1; }
check 1 "$umbra" reproduce "$src/samples/scenarios/umbra_t_junction.xml" --steps 5 --add-agent bicycle,1e6,1e6,5,3 --out "$tmp/r2"
check 0 "$umbra" drive --steps 12 --out "$tmp/drive" --frames
head -1 "$tmp/drive/steps.csv" | grep -q "^step,time_s,s_m,ego_x,ego_y,ego_orientation,ego_velocity,ego_acceleration,max_risk,phantoms,tracked,collision," || { echo "FAIL: drive steps.csv header"; fail=1; }
[ "$(wc -l < "$tmp/drive/steps.csv")" = 13 ] || { echo "FAIL: drive --steps 12 rows"; fail=1; }
for k in mode rmax steps collision collision_step min_velocity goal_reached step_us_p50 step_us_p99; do
  grep -q "\"$k\": " "$tmp/drive/summary.json" || { echo "FAIL: drive summary key $k"; fail=1; }
done
[ -f "$tmp/drive/frames/step_0005.png" ] || { echo "FAIL: drive frames"; fail=1; }
check 1 "$umbra" drive --mode fastest
check 1 "$umbra" drive --add-agent bicycle,1e6,1e6,5,3
check 1 "$umbra" drive --add-agent spaceship,0,0,1,1
check 2 "$umbra" drive /nonexistent.xml
# The bundled scenario does not open with the ego inside another obstacle;
# an ego CSV that drives into the parked truck gets a warning naming it.
check 0 "$umbra" run --steps 120
grep -q "is inside obstacle" /tmp/umbra_cli_out && { echo "FAIL: the bundled run puts the sensor inside an obstacle"; fail=1; }
printf 'step,x,y,orientation,velocity\n0,-10,6.5,0,0\n1,-10,6.5,0,0\n2,-30,-1.75,0,0\n' > "$tmp/into_truck.csv"
check 0 "$umbra" run --ego "$tmp/into_truck.csv"
grep -q "warning: .*a sensor of the ego is inside obstacle 1000 (truck) at steps 0-1" /tmp/umbra_cli_out || { echo "FAIL: sensor-inside warning"; cat /tmp/umbra_cli_out; fail=1; }
# Profiles and cadence (docs/safety.md, "Profiles").
check 0 "$umbra" config --profile strict
"$umbra" config --profile strict | grep -q "^harm_parties: both " || { echo "FAIL: config --profile strict"; fail=1; }
"$umbra" config | grep -q "^profile: paper " || { echo "FAIL: config default profile"; fail=1; }
"$umbra" config --parity | grep -q '^| `vehicle_fit` | partial | whole |' || { echo "FAIL: config --parity"; fail=1; }
check 1 "$umbra" config --profile lenient
check 1 "$umbra" config --bogus
check 1 "$umbra" run --profile lenient
check 1 "$umbra" run --cadence 0
check 1 "$umbra" drive --cadence 2.5
printf 'profile: strict\nr_max: 0.2\n' > "$tmp/strict.yaml"
"$umbra" config --config "$tmp/strict.yaml" | grep -q "^vehicle_fit: whole " || { echo "FAIL: config file profile"; fail=1; }
check 0 "$umbra" run --steps 9 --cadence 3 --profile strict --out "$tmp/k3"
[ "$(wc -l < "$tmp/k3/steps.csv")" = 4 ] || { echo "FAIL: run --cadence 3 logs every 3rd step"; fail=1; }
grep -q '"profile": "strict"' "$tmp/k3/summary.json" || { echo "FAIL: run summary profile"; fail=1; }
check 0 "$umbra" drive --steps 9 --cadence 3 --mode frenetix-occlusion --out "$tmp/dk3"
[ "$(tail -n +2 "$tmp/dk3/steps.csv" | awk -F, '{print $17}' | tr -d '\n')" = 100100100 ] || { echo "FAIL: drive module_ran"; fail=1; }
# Typed options (CLI11): no silent conversion of fractions, infinities or
# numbers beyond an int; --name=value; options after the scenario.
check 1 "$umbra" run --steps 2.5
check 1 "$umbra" run --steps inf
check 1 "$umbra" run --threads 1e10
check 1 "$umbra" drive --replan-every 1e12
check 1 "$umbra" drive --steps inf
check 1 "$umbra" run --steps
check 0 "$umbra" run --steps=2 --resolution=0.5 --out="$tmp/eq"
[ "$(wc -l < "$tmp/eq/steps.csv")" = 3 ] || { echo "FAIL: --steps=2"; fail=1; }
check 0 "$umbra" drive --steps=3 --rmax=inf
check 0 "$umbra" run "$src/samples/scenarios/umbra_t_junction.xml" --steps 1
# Options apply over the profile whatever their order on the line.
check 0 "$umbra" run --resolution 0.5 --profile strict --steps 1 --out "$tmp/order"
grep -q '"resolution_m": 0.5' "$tmp/order/summary.json" || { echo "FAIL: option before --profile lost"; fail=1; }
# --report and --video on run and drive (the page itself: tests/cli_report.sh).
check 0 "$umbra" run --steps 4 --out "$tmp/rep" --report
[ -s "$tmp/rep/report.html" ] && [ -s "$tmp/rep/frames/step_0003.png" ] || { echo "FAIL: run --report"; fail=1; }
check 0 "$umbra" drive --steps 4 --out "$tmp/drep" --report
[ -s "$tmp/drep/report.html" ] || { echo "FAIL: drive --report"; fail=1; }
check 1 "$umbra" run --report
# Without ffmpeg on PATH, --video is refused before the run: nothing written.
env PATH=/nonexistent "$umbra" run --steps 2 --out "$tmp/novideo" --video "$tmp/novideo/v.mp4" >"$tmp/nv.txt" 2>&1
[ $? = 2 ] && grep -q "needs ffmpeg" "$tmp/nv.txt" && [ ! -e "$tmp/novideo/steps.csv" ] || { echo "FAIL: --video without ffmpeg"; cat "$tmp/nv.txt"; fail=1; }
# Lanelet2 maps: both shared maps validate (counts of lanelet relations in
# the raw files: 371 and 48); a map naming a missing node exits 2 with FILE:LINE.
if [ -d "$shared/maps/lanelet2" ]; then
  check 0 "$umbra" validate "$shared/maps/lanelet2/mapping_example.osm" "$shared/maps/lanelet2/autoware_test_map.osm"
  grep -q "lanelets 371:" /tmp/umbra_cli_out && grep -q "lanelets 48:" /tmp/umbra_cli_out &&
    grep -q "static occluder segments 104" /tmp/umbra_cli_out || { echo "FAIL: validate Lanelet2 maps"; cat /tmp/umbra_cli_out; fail=1; }
  check 0 "$umbra" validate --origin 49.0,8.4 --projection utm "$shared/maps/lanelet2/mapping_example.osm"
fi
check 1 "$umbra" validate --origin 49.0 "$src/samples/scenarios/umbra_t_junction.xml"
printf '%s\n' "<osm>" "<node id='1' lat='49' lon='8'/>" "<way id='2'><nd ref='1'/><nd ref='9'/></way>" \
  "<relation id='3'><member type='way' role='left' ref='2'/><member type='way' role='right' ref='2'/>" \
  "<tag k='type' v='lanelet'/></relation>" "</osm>" >"$tmp/bad.osm"
check 2 "$umbra" validate "$tmp/bad.osm"
grep -q "bad.osm:3: way 2 references missing node 9" /tmp/umbra_cli_out || { echo "FAIL: bad Lanelet2 map message"; cat /tmp/umbra_cli_out; fail=1; }
exit $fail
