#!/usr/bin/env bash
# The inputs of run, drive and compare besides the scenario file
# (docs/inputs.md): --obstacles (object lists), --ego-obstacle, --start and
# --goal; their errors are exit 2 (unusable files) or 1 (malformed options).
set -u
umbra=$1; src=$2; shared=$3; required=${4:-0}
fail=0
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
out=$tmp/out
py=/usr/bin/python3
# check RC PATTERN CMD...: exit code RC within 120 s, output matching PATTERN.
check() {
  local want=$1 pat=$2; shift 2
  timeout 120 "$@" >"$out" 2>&1; local rc=$?
  if [ "$rc" != "$want" ]; then echo "FAIL (rc $rc, want $want): $*"; cat "$out"; fail=1; return; fi
  grep -q -- "$pat" "$out" || { echo "FAIL (no '$pat'): $*"; cat "$out"; fail=1; }
}
# column NAME FILE ROW: the value of a CSV column in data row ROW (1 = first).
column() { awk -F, -v n="$1" -v r="$3" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == n) c = i } NR == r + 1 { print $c }' "$2"; }

# --obstacles: a parked car behind the bundled ego's start is one more
# visible obstacle at step 0 and hides road (less visible area).
check 0 "steps" "$umbra" run --steps 3 --out "$tmp/plain"
printf 'step,id,type,x,y,orientation,length,width,velocity\n0,900001,car,-53,-1.75,0,4.5,1.8,0\n' > "$tmp/car.csv"
check 0 "steps" "$umbra" run --steps 3 --obstacles "$tmp/car.csv" --out "$tmp/car"
v0=$(column visible_obstacles "$tmp/plain/steps.csv" 1); v1=$(column visible_obstacles "$tmp/car/steps.csv" 1)
[ "$v1" -eq $((v0 + 1)) ] || { echo "FAIL: --obstacles car not seen ($v0 -> $v1)"; fail=1; }
a0=$(column visible_area_m2 "$tmp/plain/steps.csv" 1); a1=$(column visible_area_m2 "$tmp/car/steps.csv" 1)
awk -v a="$a0" -v b="$a1" 'BEGIN { exit !(b < a - 1) }' || { echo "FAIL: the car hides nothing ($a0 -> $a1)"; fail=1; }
# The same object list for compare (both variants see the car).
check 0 "" "$umbra" compare "$src/samples/scenarios/umbra_t_junction.xml" --steps 2 --obstacles "$tmp/car.csv"
# Unusable object lists: exit 2 with the file and line.
printf 'step,id,type,x,y,orientation,length,width,velocity\n0,1,car,0,0,0,4,2\n' > "$tmp/short.csv"
check 2 "short.csv:2: missing value for 'velocity'" "$umbra" run --steps 1 --obstacles "$tmp/short.csv"
id=$(grep -o '<dynamicObstacle id="[0-9]*"' "$src/samples/scenarios/umbra_t_junction.xml" | head -1 | grep -o '[0-9]*')
printf 'step,id,type,x,y,orientation,length,width,velocity\n0,%s,car,0,0,0,4,2,0\n' "$id" > "$tmp/clash.csv"
check 2 "clash.csv:2: obstacle id $id is already used" "$umbra" run --steps 1 --obstacles "$tmp/clash.csv"
check 2 "cannot open obstacle CSV" "$umbra" drive --steps 1 --obstacles "$tmp/none.csv"
# An object list far from everything (usable with any map).
printf 'step,id,type,x,y,orientation,length,width,velocity\n0,1,car,1e6,1e6,0,4.5,1.8,0\n' > "$tmp/far_car.csv"

# Static occluders from an occupancy grid and a point cloud: a wall 10 m ahead
# of the bundled ego across its lane hides road (less visible area than plain).
$py - "$tmp" <<'PY'
import sys
d = sys.argv[1]
w, h, res, ox, oy = 20, 20, 0.5, -40.0, -6.0
rows = []
for r in range(h):          # row 0 is the top (largest y)
    y = oy + (h - 1 - r + 0.5) * res
    wall = int((-35 - ox) / res)  # the column at x = -35
    rows.append(bytes(0 if c == wall and -4 <= y <= 0.5 else 254 for c in range(w)))
open(f"{d}/wall.pgm", "wb").write(b"P5\n# a wall\n%d %d\n255\n" % (w, h) + b"".join(rows))
open(f"{d}/wall.yaml", "w").write(f"image: wall.pgm\nresolution: {res}\norigin: [{ox}, {oy}, 0.0]\n"
                                  "occupied_thresh: 0.65\nfree_thresh: 0.196\nnegate: 0\n")
pts = [(-35.0, -4 + 0.1 * i, 0.5 + 0.2 * k) for i in range(46) for k in range(11)]
open(f"{d}/wall.pcd", "w").write("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
    f"WIDTH {len(pts)}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {len(pts)}\nDATA ascii\n"
    + "".join(f"{x} {y} {z}\n" for x, y, z in pts))
open(f"{d}/bad.pgm", "wb").write(b"P5\n20 20\n255\n" + bytes(10))
open(f"{d}/bad.yaml", "w").write("image: bad.pgm\nresolution: 0.5\norigin: [0, 0, 0]\n")
PY
for kind in occupancy-grid:wall.yaml point-cloud:wall.pcd; do
  check 0 "steps" "$umbra" run --steps 1 --"${kind%%:*}" "$tmp/${kind#*:}" --out "$tmp/${kind%%:*}"
  a2=$(column visible_area_m2 "$tmp/${kind%%:*}/steps.csv" 1)
  awk -v a="$a0" -v b="$a2" 'BEGIN { exit !(b < a - 5) }' || { echo "FAIL: --${kind%%:*} wall hides nothing ($a0 -> $a2)"; fail=1; }
done
check 2 "bad.pgm" "$umbra" run --steps 1 --occupancy-grid "$tmp/bad.yaml"
check 2 "none.pcd" "$umbra" drive --steps 1 --point-cloud "$tmp/none.pcd"

# Lanelet2 maps with --start and --goal: run follows the route (to its end
# without --steps),
# drive reaches the goal (a start and goal on one lanelet, picked from the file).
for map in autoware_test_map mapping_example; do
  f=$shared/maps/lanelet2/$map.osm
  if [ ! -f "$f" ]; then [ "$required" = 1 ] && { echo "FAIL: $f missing"; fail=1; }; continue; fi
  read -r sx sy h gx gy <<<"$($py "$src/tests/lanelet2_start_goal.py" "$f")"
  # 0.5 m cells and at most 40 steps: mapping_example has 371 lanelets, and
  # the sanitizer trees run this too.
  check 0 "steps" "$umbra" run "$f" --start "$sx,$sy,$h,5" --goal "$gx,$gy" --obstacles "$tmp/far_car.csv" \
    --resolution 0.5 --steps 40 --out "$tmp/$map-run"
  n=$(($(wc -l < "$tmp/$map-run/steps.csv") - 1))
  [ "$n" -gt 10 ] || { echo "FAIL: run on $map stopped after $n steps"; fail=1; }
  check 0 "goal reached" "$umbra" drive "$f" --start "$sx,$sy,$h,5" --goal "$gx,$gy,3" --resolution 0.5 --steps 40
  # --ego FILE.csv on the map: 20 steps from the start towards the goal.
  awk -v x="$sx" -v y="$sy" -v gx="$gx" -v gy="$gy" -v h="$h" 'BEGIN { print "step,x,y,orientation,velocity";
    for (k = 0; k < 20; k++) printf "%d,%.4f,%.4f,%s,5\n", k, x + (gx - x) * k / 20, y + (gy - y) * k / 20, h }' \
    > "$tmp/$map-ego.csv"
  check 0 "20 steps" "$umbra" run "$f" --ego "$tmp/$map-ego.csv" --obstacles "$tmp/far_car.csv" --resolution 0.5
done

# --start and --goal: on a copy of the bundled scenario without its planning
# problem, drive needs both; with them it reaches the goal 25 m ahead.
$py - "$src/samples/scenarios/umbra_t_junction.xml" "$tmp/noplan.xml" <<'PY'
import re, sys
x = open(sys.argv[1]).read()
open(sys.argv[2], "w").write(re.sub(r"<planningProblem.*?</planningProblem>", "", x, flags=re.S))
PY
check 2 "planning problem" "$umbra" drive "$tmp/noplan.xml" --steps 5
check 2 "--start without a goal" "$umbra" drive "$tmp/noplan.xml" --steps 5 --start -45,-1.75,0,7
check 1 "--start takes x,y,heading,velocity" "$umbra" drive --start -45,-1.75,0
check 1 "--goal takes x,y\[,radius\]" "$umbra" drive --goal a,b
check 0 "" "$umbra" drive "$tmp/noplan.xml" --start -45,-1.75,0,7 --goal -20,-1.75,3 --out "$tmp/drive"
grep -q '"goal_reached": true' "$tmp/drive/summary.json" || { echo "FAIL: --goal not reached"; cat "$tmp/drive/summary.json"; fail=1; }
x0=$(column ego_x "$tmp/drive/steps.csv" 1)
awk -v x="$x0" 'BEGIN { exit !(x > -45.5 && x < -44) }' || { echo "FAIL: drive did not start at --start ($x0)"; fail=1; }

# --ego-obstacle on a recorded scenario: the obstacle's path is the ego's,
# and it is no longer an obstacle (the sensor is never inside it).
wolfsburg=$shared/scenarios/OcclusionAwareMotionPlanning/evaluation_occlusion_tracking/DEU_Wolfsburg-5_1_T-3.xml
if [ -f "$wolfsburg" ]; then
  read -r oid ox oy <<<"$($py - "$wolfsburg" <<'PY'
import sys, xml.etree.ElementTree as ET
o = ET.parse(sys.argv[1]).getroot().find("dynamicObstacle")
p = o.find("initialState/position/point")
print(o.get("id"), p.findtext("x"), p.findtext("y"))
PY
)"
  # The same path given as --ego FILE.csv puts the sensor inside the obstacle
  # (the warning names it); with --ego-obstacle it is no obstacle any more.
  $py - "$wolfsburg" "$oid" > "$tmp/self.csv" <<'PY'
import sys, xml.etree.ElementTree as ET
o = next(d for d in ET.parse(sys.argv[1]).getroot().iter("dynamicObstacle") if d.get("id") == sys.argv[2])
print("step,x,y,orientation,velocity")
for s in [o.find("initialState")] + list(o.find("trajectory")):
    p = s.find("position/point")
    print(f"{s.findtext('time/exact')},{p.findtext('x')},{p.findtext('y')},{s.findtext('orientation/exact')},"
          f"{s.findtext('velocity/exact')}")
PY
  check 0 "is inside obstacle $oid" "$umbra" run "$wolfsburg" --ego "$tmp/self.csv" --steps 20
  check 0 "steps" "$umbra" run "$wolfsburg" --ego-obstacle "$oid" --steps 20 --out "$tmp/self"
  ex=$(column ego_x "$tmp/self/steps.csv" 1); ey=$(column ego_y "$tmp/self/steps.csv" 1)
  awk -v a="$ex" -v b="$ey" -v x="$ox" -v y="$oy" 'BEGIN { exit !((a-x)^2 + (b-y)^2 < 1e-4) }' \
    || { echo "FAIL: --ego-obstacle ego starts at ($ex, $ey), obstacle at ($ox, $oy)"; fail=1; }
  grep -q "is inside obstacle" "$out" && { echo "FAIL: the ego obstacle still occludes"; cat "$out"; fail=1; }
  check 1 "--ego and --ego-obstacle" "$umbra" run "$wolfsburg" --ego-obstacle "$oid" --ego route
  check 2 "--ego-obstacle 424242: no such obstacle" "$umbra" run "$wolfsburg" --ego-obstacle 424242
elif [ "$required" = 1 ]; then
  echo "FAIL: shared scenarios required but $wolfsburg is missing"; fail=1
fi
exit $fail
