#!/usr/bin/env python3
# For tests/cli_inputs.sh: a start and a goal on one road lanelet of a
# Lanelet2 map (the first long one whose bounds run the same way).
# Prints "x y heading gx gy", 20 % and 80 % along it,
# in the frame umbra reads (local_x/local_y, or
# an equirectangular approximation of the local transverse Mercator around
# the first node: within millimetres at these distances).
import math, sys, xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
R = 6378137.0
nodes, first = {}, None
for n in root.iter("node"):
    t = {k.get("k"): k.get("v") for k in n.iter("tag")}
    lat, lon = float(n.get("lat")), float(n.get("lon"))
    if first is None: first = (lat, lon)
    if "local_x" in t: nodes[n.get("id")] = (float(t["local_x"]), float(t["local_y"]))
    else: nodes[n.get("id")] = (math.radians(lon - first[1]) * R * math.cos(math.radians(first[0])), math.radians(lat - first[0]) * R)
ways = {w.get("id"): [nodes[nd.get("ref")] for nd in w.iter("nd")] for w in root.iter("way")}
lanes = []
for r in root.iter("relation"):
    t = {k.get("k"): k.get("v") for k in r.iter("tag")}
    if t.get("type") != "lanelet" or t.get("subtype", "road") != "road": continue
    m = {x.get("role"): x.get("ref") for x in r.iter("member")}
    if "left" in m and "right" in m: lanes.append((ways[m["left"]], ways[m["right"]]))
def mid(a, b): return ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
for left, right in lanes:
    if len(left) < 2 or math.dist(left[0], right[0]) > math.dist(left[0], right[-1]): continue  # same direction only
    s0, s1 = mid(left[0], right[0]), mid(left[-1], right[-1])
    if math.dist(s0, s1) < 20: continue
    h = math.atan2(s1[1] - s0[1], s1[0] - s0[0])
    # Left bound on the left of the direction of travel.
    if (math.cos(h) * (left[0][1] - s0[1]) - math.sin(h) * (left[0][0] - s0[0])) < 0: continue
    a = 0.2; sx, sy = s0[0] + a * (s1[0] - s0[0]), s0[1] + a * (s1[1] - s0[1])
    b = 0.8; gx, gy = s0[0] + b * (s1[0] - s0[0]), s0[1] + b * (s1[1] - s0[1])
    print(f"{sx:.3f} {sy:.3f} {h:.5f} {gx:.3f} {gy:.3f}"); break
