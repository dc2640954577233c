#!/usr/bin/env python3
"""Writes umbra_t_junction.xml, umbra's bundled default scenario (CommonRoad 2020a).

A T-junction: a straight two-lane east-west main road (x from -60 to 60, one
3.5 m lane each way, eastbound y in [-3.5, 0], westbound y in [0, 3.5]) and a
two-lane side road going north (x in [-3.5, 3.5], y from 7 to 60). The junction
area is x in [-7, 7], y in [-3.5, 7]; its six lanelets are the two straight
throughs and the four turns, whose bounds are concentric quarter circles around
the corner points (-7, 7) and (7, 7), sampled at most 1 m apart. Sidewalks
(2 m) run along the north edge of the main road on both sides of the side road,
round the two corners, up both sides of the side road, and along the south edge.

The ego vehicle comes from the west on the eastbound lane and turns left into
the side road. A truck parked on the north-west corner hides the side road from
it; a building stands on the north-east corner; a car comes from the east on
the westbound lane and goes straight through; a pedestrian walks east on the
north sidewalk west of the side road.

Plain python3, standard library only, deterministic. Usage:
  make_t_junction.py            write umbra_t_junction.xml next to this script
  make_t_junction.py OUT.xml    write it elsewhere
  make_t_junction.py --check    only verify that the file next to this script
                                is exactly what this script writes
Every run validates the written file and fails loudly (exit 1) on any problem.
"""

import math
import os
import re
import sys
import xml.etree.ElementTree as ET

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_OUT = os.path.join(HERE, "umbra_t_junction.xml")

W = 3.5            # lane width
SW = 2.0           # sidewalk width
X_END = 60.0       # main road from -X_END to X_END
Y_END = 60.0       # side road up to Y_END
J = 7.0            # junction: x in [-J, J], side road starts at y = J
ARC_SEGMENTS = 17  # every quarter circle: 17 segments, at most 0.97 m at r = 10.5
DT = 0.1
STEPS = 80         # dynamic obstacle states for time steps 1..STEPS

SPEED_LIMIT = 13.89  # 50 km/h, sign 274
EGO_START = (-45.0, -1.75)
EGO_V = 7.0
CAR_START_X = 55.0
CAR_V = 12.0
PED_START_X = -25.0
PED_V = 1.4
TRUCK = dict(center=(-10.0, 6.5), length=10.0, width=3.0, orientation=0.0)
BUILDING = dict(center=(16.0, 14.0), length=16.0, width=8.0, orientation=0.0)
GOAL = dict(center=(1.75, 45.0), length=10.0, width=3.0, orientation=math.pi / 2)


def r4(v):
    """Rounds to 4 decimals, without negative zero."""
    v = round(v, 4)
    return 0.0 if v == 0 else v


def fmt(v):
    """At most 4 decimals, no trailing zeros: -60, 3.5, 1.5708."""
    s = "%.4f" % r4(v)
    s = s.rstrip("0").rstrip(".")
    return "0" if s in ("", "-0") else s


def pt(x, y):
    return (r4(x), r4(y))


# ---------------------------------------------------------------- geometry

def grid(a, b, step=5.0):
    """a, then the multiples of `step` strictly between a and b, then b (either direction)."""
    lo, hi = min(a, b), max(a, b)
    inner = []
    k = math.floor(lo / step) + 1
    while k * step < hi - 1e-9:
        if k * step > lo + 1e-9:
            inner.append(k * step)
        k += 1
    vals = [lo] + inner + [hi]
    return vals if a <= b else vals[::-1]


def linspace(a, b, n):
    return [a + (b - a) * k / n for k in range(n + 1)]


def hline(xs, y):
    return [pt(x, y) for x in xs]


def vline(x, ys):
    return [pt(x, y) for y in ys]


def arc(c, r, a0_deg, a1_deg, n=ARC_SEGMENTS):
    """Points on a circle around c from angle a0 to a1 (degrees, CCW from +x)."""
    out = []
    for a in linspace(a0_deg, a1_deg, n):
        t = math.radians(a)
        # exact values at multiples of 90 degrees
        ca = {0: 1.0, 90: 0.0, 180: -1.0, 270: 0.0, -90: 0.0}.get(a, math.cos(t))
        sa = {0: 0.0, 90: 1.0, 180: 0.0, 270: -1.0, -90: -1.0}.get(a, math.sin(t))
        out.append(pt(c[0] + r * ca, c[1] + r * sa))
    return out


def rev(points):
    return list(reversed(points))


X_WEST = grid(-X_END, -J)   # -60, -55, ..., -10, -7
X_EAST = grid(J, X_END)     # 7, 10, 15, ..., 60
Y_SIDE = grid(J, Y_END)     # 7, 10, 15, ..., 60
X_MID = linspace(-J, J, 14)  # -7, -6, ..., 7
C_W = (-J, J)  # centre of the north-west corner arcs
C_E = (J, J)   # centre of the north-east corner arcs

# Canonical arcs, reused reversed where two lanelets share them, so that shared
# boundaries are the identical points.
ARC_W_R7 = arc(C_W, 7.0, -90, 0)     # (-7, 0) -> (0, 7)
ARC_W_R105 = arc(C_W, 10.5, -90, 0)  # (-7, -3.5) -> (3.5, 7)
ARC_W_R35 = arc(C_W, 3.5, -90, 0)    # (-7, 3.5) -> (-3.5, 7): the corner kerb
ARC_W_R15 = arc(C_W, 1.5, -90, 0)    # (-7, 5.5) -> (-5.5, 7)
ARC_E_R7 = arc(C_E, 7.0, 180, 270)     # (0, 7) -> (7, 0)
ARC_E_R105 = arc(C_E, 10.5, 180, 270)  # (-3.5, 7) -> (7, -3.5)
ARC_E_R35 = arc(C_E, 3.5, 180, 270)    # (3.5, 7) -> (7, 3.5): the corner kerb
ARC_E_R15 = arc(C_E, 1.5, 180, 270)    # (5.5, 7) -> (7, 5.5)

ROAD, SIDEWALK = "urban", "sidewalk"

# id: (description, left bound, right bound, left marking, right marking, type, sign)
LANELETS = {
    1: ("main road west arm, eastbound", hline(X_WEST, 0), hline(X_WEST, -W),
        "dashed", "solid", ROAD, 500),
    2: ("main road west arm, westbound", hline(rev(X_WEST), 0), hline(rev(X_WEST), W),
        "dashed", "solid", ROAD, 500),
    3: ("main road east arm, eastbound", hline(X_EAST, 0), hline(X_EAST, -W),
        "dashed", "solid", ROAD, 501),
    4: ("main road east arm, westbound", hline(rev(X_EAST), 0), hline(rev(X_EAST), W),
        "dashed", "solid", ROAD, 501),
    5: ("side road, northbound", vline(0, Y_SIDE), vline(W, Y_SIDE),
        "dashed", "solid", ROAD, 502),
    6: ("side road, southbound", vline(0, rev(Y_SIDE)), vline(-W, rev(Y_SIDE)),
        "dashed", "solid", ROAD, 502),
    7: ("junction, eastbound straight through", hline(X_MID, 0), hline(X_MID, -W),
        "no_marking", "no_marking", ROAD, 500),
    8: ("junction, westbound straight through", hline(rev(X_MID), 0), hline(rev(X_MID), W),
        "no_marking", "no_marking", ROAD, 501),
    9: ("junction, left turn eastbound -> north", ARC_W_R7, ARC_W_R105,
        "no_marking", "no_marking", ROAD, 500),
    10: ("junction, right turn southbound -> west", rev(ARC_W_R7), rev(ARC_W_R35),
         "no_marking", "no_marking", ROAD, 502),
    11: ("junction, left turn southbound -> east", ARC_E_R7, ARC_E_R105,
         "no_marking", "no_marking", ROAD, 502),
    12: ("junction, right turn westbound -> north", rev(ARC_E_R7), rev(ARC_E_R35),
         "no_marking", "no_marking", ROAD, 501),
    13: ("sidewalk north of the main road, west of the side road",
         hline(X_WEST, W + SW), hline(X_WEST, W), "no_marking", "no_marking", SIDEWALK, None),
    14: ("sidewalk round the north-west corner", ARC_W_R15, ARC_W_R35,
         "no_marking", "no_marking", SIDEWALK, None),
    15: ("sidewalk west of the side road", vline(-W - SW, Y_SIDE), vline(-W, Y_SIDE),
         "no_marking", "no_marking", SIDEWALK, None),
    16: ("sidewalk east of the side road", vline(W + SW, rev(Y_SIDE)), vline(W, rev(Y_SIDE)),
         "no_marking", "no_marking", SIDEWALK, None),
    17: ("sidewalk round the north-east corner", ARC_E_R15, ARC_E_R35,
         "no_marking", "no_marking", SIDEWALK, None),
    18: ("sidewalk north of the main road, east of the side road",
         hline(X_EAST, W + SW), hline(X_EAST, W), "no_marking", "no_marking", SIDEWALK, None),
    19: ("sidewalk south of the main road, west part", hline(X_WEST, -W),
         hline(X_WEST, -W - SW), "no_marking", "no_marking", SIDEWALK, None),
    20: ("sidewalk south of the main road, junction part", hline(X_MID, -W),
         hline(X_MID, -W - SW), "no_marking", "no_marking", SIDEWALK, None),
    21: ("sidewalk south of the main road, east part", hline(X_EAST, -W),
         hline(X_EAST, -W - SW), "no_marking", "no_marking", SIDEWALK, None),
}

SUCCESSORS = {
    1: [7, 9], 4: [8, 12], 6: [10, 11],
    7: [3], 8: [2], 9: [5], 10: [2], 11: [3], 12: [5],
    13: [14], 14: [15], 16: [17], 17: [18], 19: [20], 20: [21],
}
PREDECESSORS = {}
for _a, _succ in SUCCESSORS.items():
    for _b in _succ:
        PREDECESSORS.setdefault(_b, []).append(_a)

# Lanes sharing their left bound, driving in opposite directions.
OPPOSITE_PAIRS = [(1, 2), (3, 4), (5, 6), (7, 8), (9, 10), (11, 12)]
ADJ_LEFT = {}
for _a, _b in OPPOSITE_PAIRS:
    ADJ_LEFT[_a] = (_b, "opposite")
    ADJ_LEFT[_b] = (_a, "opposite")

# Speed-limit signs, one per arm, at its outer end on the kerb.
SIGNS = {500: pt(-58.0, -4.5), 501: pt(58.0, 4.5), 502: pt(-4.5, 58.0)}

# Intersection: incoming id -> (incoming lanelet, right, straight, left).
INTERSECTION_ID = 600
INCOMINGS = {
    601: (1, [], [7], [9]),    # from the west
    602: (4, [12], [8], []),   # from the east
    603: (6, [10], [], [11]),  # from the north
}

TRUCK_ID, BUILDING_ID, CAR_ID, PED_ID = 1000, 1001, 1002, 1003
PLANNING_PROBLEM_ID = 100


def car_state(step):
    return pt(CAR_START_X - CAR_V * DT * step, W / 2)


def ped_state(step):
    return pt(PED_START_X + PED_V * DT * step, W + SW / 2)


# ---------------------------------------------------------------- writing

class Out:
    def __init__(self):
        self.lines = []
        self.depth = 0

    def line(self, s):
        self.lines.append("  " * self.depth + s)

    def open(self, s):
        self.line(s)
        self.depth += 1

    def close(self, s):
        self.depth -= 1
        self.line(s)

    def leaf(self, tag, text):
        self.line("<%s>%s</%s>" % (tag, text, tag))

    def point(self, p):
        self.open("<point>")
        self.leaf("x", fmt(p[0]))
        self.leaf("y", fmt(p[1]))
        self.close("</point>")

    def exact(self, tag, v):
        self.open("<%s>" % tag)
        self.leaf("exact", v if isinstance(v, str) else fmt(v))
        self.close("</%s>" % tag)

    def rectangle(self, length, width, orientation=None, center=None):
        self.open("<rectangle>")
        self.leaf("length", fmt(length))
        self.leaf("width", fmt(width))
        if orientation is not None:
            self.leaf("orientation", fmt(orientation))
        if center is not None:
            self.open("<center>")
            self.leaf("x", fmt(center[0]))
            self.leaf("y", fmt(center[1]))
            self.close("</center>")
        self.close("</rectangle>")

    def text(self):
        return "\n".join(self.lines) + "\n"


def write_state(o, tag, pos, orientation, step, velocity):
    o.open("<%s>" % tag)
    o.open("<position>")
    o.point(pos)
    o.close("</position>")
    o.exact("orientation", orientation)
    o.exact("time", str(step))
    o.exact("velocity", velocity)
    o.close("</%s>" % tag)


def write_static(o, oid, otype, box):
    o.open('<staticObstacle id="%d">' % oid)
    o.leaf("type", otype)
    o.open("<shape>")
    o.rectangle(box["length"], box["width"])
    o.close("</shape>")
    o.open("<initialState>")
    o.open("<position>")
    o.point(pt(*box["center"]))
    o.close("</position>")
    o.exact("orientation", box["orientation"])
    o.exact("time", "0")
    o.close("</initialState>")
    o.close("</staticObstacle>")


def build():
    o = Out()
    o.line("<?xml version='1.0' encoding='UTF-8'?>")
    o.open('<commonRoad timeStepSize="%s" commonRoadVersion="2020a" author="umbra" '
           'affiliation="umbra project" source="samples/scenarios/make_t_junction.py" '
           'benchmarkID="ZAM_UmbraTJunction-1_1_T-1" date="2025-01-01">' % fmt(DT))
    o.open("<location>")
    o.leaf("geoNameId", "-999")
    o.leaf("gpsLatitude", "999")
    o.leaf("gpsLongitude", "999")
    o.close("</location>")
    o.open("<scenarioTags>")
    for tag in ("intersection", "oncoming_traffic", "turn_left", "two_lane", "urban"):
        o.line("<%s/>" % tag)
    o.close("</scenarioTags>")

    for lid in sorted(LANELETS):
        desc, left, right, lm, rm, ltype, sign = LANELETS[lid]
        o.line("<!-- %d: %s -->" % (lid, desc))
        o.open('<lanelet id="%d">' % lid)
        for tag, bound, marking in (("leftBound", left, lm), ("rightBound", right, rm)):
            o.open("<%s>" % tag)
            for p in bound:
                o.point(p)
            o.leaf("lineMarking", marking)
            o.close("</%s>" % tag)
        for p in PREDECESSORS.get(lid, []):
            o.line('<predecessor ref="%d"/>' % p)
        for s in SUCCESSORS.get(lid, []):
            o.line('<successor ref="%d"/>' % s)
        if lid in ADJ_LEFT:
            o.line('<adjacentLeft ref="%d" drivingDir="%s"/>' % ADJ_LEFT[lid])
        o.leaf("laneletType", ltype)
        if ltype == SIDEWALK:
            o.leaf("userBidirectional", "pedestrian")
        if sign is not None:
            o.line('<trafficSignRef ref="%d"/>' % sign)
        o.close("</lanelet>")

    for sid in sorted(SIGNS):
        o.open('<trafficSign id="%d">' % sid)
        o.open("<trafficSignElement>")
        o.leaf("trafficSignID", "274")
        o.leaf("additionalValue", fmt(SPEED_LIMIT))
        o.close("</trafficSignElement>")
        o.open("<position>")
        o.point(SIGNS[sid])
        o.close("</position>")
        o.leaf("virtual", "false")
        o.close("</trafficSign>")

    o.open('<intersection id="%d">' % INTERSECTION_ID)
    for iid in sorted(INCOMINGS):
        inc, right, straight, left = INCOMINGS[iid]
        o.open('<incoming id="%d">' % iid)
        o.line('<incomingLanelet ref="%d"/>' % inc)
        for tag, refs in (("successorsRight", right), ("successorsStraight", straight),
                          ("successorsLeft", left)):
            for r in refs:
                o.line('<%s ref="%d"/>' % (tag, r))
        o.close("</incoming>")
    o.close("</intersection>")

    o.line("<!-- parked truck on the north-west corner: hides the side road from the ego -->")
    write_static(o, TRUCK_ID, "truck", TRUCK)
    o.line("<!-- building on the north-east corner -->")
    write_static(o, BUILDING_ID, "building", BUILDING)

    o.line("<!-- car on the westbound lane, from the east, straight through the junction -->")
    o.open('<dynamicObstacle id="%d">' % CAR_ID)
    o.leaf("type", "car")
    o.open("<shape>")
    o.rectangle(4.5, 1.8)
    o.close("</shape>")
    write_state(o, "initialState", car_state(0), math.pi, 0, CAR_V)
    o.open("<trajectory>")
    for k in range(1, STEPS + 1):
        write_state(o, "state", car_state(k), math.pi, k, CAR_V)
    o.close("</trajectory>")
    o.close("</dynamicObstacle>")

    o.line("<!-- pedestrian walking east on the north sidewalk, west of the side road -->")
    o.open('<dynamicObstacle id="%d">' % PED_ID)
    o.leaf("type", "pedestrian")
    o.open("<shape>")
    o.open("<circle>")
    o.leaf("radius", "0.35")
    o.close("</circle>")
    o.close("</shape>")
    write_state(o, "initialState", ped_state(0), 0.0, 0, PED_V)
    o.open("<trajectory>")
    for k in range(1, STEPS + 1):
        write_state(o, "state", ped_state(k), 0.0, k, PED_V)
    o.close("</trajectory>")
    o.close("</dynamicObstacle>")

    o.line("<!-- ego: from the west on the eastbound lane, left turn into the side road -->")
    o.open('<planningProblem id="%d">' % PLANNING_PROBLEM_ID)
    o.open("<initialState>")  # the schema's order for a planning problem's initial state
    o.open("<position>")
    o.point(pt(*EGO_START))
    o.close("</position>")
    o.exact("velocity", EGO_V)
    o.exact("orientation", 0.0)
    o.exact("yawRate", 0.0)
    o.exact("slipAngle", 0.0)
    o.exact("time", "0")
    o.exact("acceleration", 0.0)
    o.close("</initialState>")
    o.open("<goalState>")
    o.open("<time>")
    o.leaf("intervalStart", "0")
    o.leaf("intervalEnd", "120")
    o.close("</time>")
    o.open("<position>")
    o.rectangle(GOAL["length"], GOAL["width"], GOAL["orientation"], GOAL["center"])
    o.close("</position>")
    o.close("</goalState>")
    o.close("</planningProblem>")
    o.close("</commonRoad>")
    return o.text()


# ---------------------------------------------------------------- validation

class Check:
    def __init__(self):
        self.failures = []

    def __call__(self, ok, what):
        if not ok:
            self.failures.append(what)
        return ok

    def stop_if_failed(self, path):
        if self.failures:
            for f in self.failures:
                print("FAIL: %s" % f, file=sys.stderr)
            raise SystemExit("%s: %d check(s) failed" % (path, len(self.failures)))


def num(el, path):
    node = el.find(path)
    if node is None:
        raise ValueError("missing <%s> in <%s>" % (path, el.tag))
    return float(node.text)


def points_of(bound):
    return [(float(p.find("x").text), float(p.find("y").text)) for p in bound.findall("point")]


def cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1])


def dist(a, b):
    return math.hypot(a[0] - b[0], a[1] - b[1])


def inside(poly, p):
    """Ray casting; points on the boundary may go either way, so test with margins."""
    x, y = p
    n, c = len(poly), False
    for i in range(n):
        (x1, y1), (x2, y2) = poly[i], poly[(i + 1) % n]
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            c = not c
    return c


def box_corners(center, length, width, orientation):
    c, s = math.cos(orientation), math.sin(orientation)
    out = []
    for dl, dw in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
        lx, wy = dl * length / 2, dw * width / 2
        out.append((center[0] + lx * c - wy * s, center[1] + lx * s + wy * c))
    return out


def box_samples(center, length, width, orientation, step=0.25):
    c, s = math.cos(orientation), math.sin(orientation)
    nl, nw = int(round(length / step)), int(round(width / step))
    for i in range(nl + 1):
        for j in range(nw + 1):
            lx, wy = -length / 2 + i * length / nl, -width / 2 + j * width / nw
            yield (center[0] + lx * c - wy * s, center[1] + lx * s + wy * c)


def segment_hits_box(a, b, center, length, width, orientation):
    """Whether segment a-b crosses the box (Liang-Barsky in the box frame)."""
    c, s = math.cos(-orientation), math.sin(-orientation)

    def local(p):
        d = sub(p, center)
        return (d[0] * c - d[1] * s, d[0] * s + d[1] * c)

    p0, p1 = local(a), local(b)
    t0, t1 = 0.0, 1.0
    d = sub(p1, p0)
    for k, half in ((0, length / 2), (1, width / 2)):
        for sign in (-1, 1):
            p, q = sign * d[k], half - sign * p0[k]
            if p == 0:
                if q < 0:
                    return False
                continue
            t = q / p
            if p < 0:
                t0 = max(t0, t)
            else:
                t1 = min(t1, t)
    return t0 <= t1


def validate(path):
    ck = Check()
    text = open(path, encoding="utf-8").read()
    root = ET.fromstring(text)
    ck(root.tag == "commonRoad", "root element is <%s>" % root.tag)
    ck(root.get("commonRoadVersion") == "2020a", "commonRoadVersion is not 2020a")
    ck(float(root.get("timeStepSize")) == DT, "timeStepSize is not %s" % DT)

    # at most 4 decimals everywhere
    for m in re.finditer(r"<(x|y|exact|length|width|radius|orientation|additionalValue)>"
                         r"([^<]*)</", text):
        v = m.group(2)
        ck(re.fullmatch(r"-?\d+(\.\d{1,4})?", v) is not None,
           "<%s>%s</%s> is not a decimal with at most 4 decimals" % (m.group(1), v, m.group(1)))

    # ids: unique over everything that has one (the schema's key)
    ids, kinds = {}, {}
    for el in root.iter():
        if "id" in el.attrib:
            i = int(el.get("id"))
            ck(i not in ids, "duplicate id %d" % i)
            ids[i] = el
            kinds.setdefault(el.tag, set()).add(i)
    lanelet_ids = kinds.get("lanelet", set())
    sign_ids = kinds.get("trafficSign", set())
    lanelet_ref_tags = {"predecessor", "successor", "adjacentLeft", "adjacentRight", "lanelet",
                        "incomingLanelet", "successorsRight", "successorsStraight",
                        "successorsLeft"}
    nrefs = 0
    for el in root.iter():
        if "ref" in el.attrib:
            nrefs += 1
            r = int(el.get("ref"))
            ck(r in ids, "<%s ref=%d>: no such id" % (el.tag, r))
            if el.tag in lanelet_ref_tags:
                ck(r in lanelet_ids, "<%s ref=%d> is not a lanelet" % (el.tag, r))
            if el.tag == "trafficSignRef":
                ck(r in sign_ids, "<trafficSignRef ref=%d> is not a traffic sign" % r)
    ck(set(kinds.get("lanelet", ())) == set(LANELETS), "lanelet ids differ from the generator's")
    ck.stop_if_failed(path)  # the checks below rely on ids and references

    # lanelets
    L = {}
    for el in root.findall("lanelet"):
        lid = int(el.get("id"))
        L[lid] = dict(
            left=points_of(el.find("leftBound")), right=points_of(el.find("rightBound")),
            pred=[int(e.get("ref")) for e in el.findall("predecessor")],
            succ=[int(e.get("ref")) for e in el.findall("successor")],
            adj_left=el.find("adjacentLeft"), adj_right=el.find("adjacentRight"),
            types=[e.text for e in el.findall("laneletType")],
            users=[e.text for e in el.findall("userBidirectional")],
            signs=[int(e.get("ref")) for e in el.findall("trafficSignRef")])
    ck(sorted(L) == list(range(1, len(L) + 1)), "lanelet ids are not 1..N")

    for lid, l in L.items():
        left, right = l["left"], l["right"]
        ck(len(left) == len(right), "lanelet %d: %d left vs %d right points"
           % (lid, len(left), len(right)))
        ck(len(left) >= 2, "lanelet %d: fewer than 2 points" % lid)
        n = min(len(left), len(right))
        for i in range(n):
            a, b = (i, i + 1) if i + 1 < n else (i - 1, i)
            ca = ((left[a][0] + right[a][0]) / 2, (left[a][1] + right[a][1]) / 2)
            cb = ((left[b][0] + right[b][0]) / 2, (left[b][1] + right[b][1]) / 2)
            if not ck(cross(sub(cb, ca), sub(left[i], right[i])) > 0,
                      "lanelet %d: left bound not on the left at point %d" % (lid, i)):
                break
        for i in range(n):
            w = dist(left[i], right[i])
            if not ck(abs(w - (SW if SIDEWALK in l["types"] else W)) < 1e-3,
                      "lanelet %d: width %.4f at point %d" % (lid, w, i)):
                break
        for bound in (left, right):
            for i in range(len(bound) - 1):
                d = dist(bound[i], bound[i + 1])
                ck(0 < d <= 5.0 + 1e-9, "lanelet %d: points %d, %d are %.3f m apart"
                   % (lid, i, i + 1, d))
        for t in l["types"]:
            ck(t in (ROAD, SIDEWALK), "lanelet %d: laneletType %s" % (lid, t))
        if SIDEWALK in l["types"]:
            ck(l["users"] == ["pedestrian"], "sidewalk %d: users %s" % (lid, l["users"]))
            ck(not l["signs"], "sidewalk %d has a speed limit" % lid)
        else:
            ck(l["types"] == [ROAD], "road lanelet %d: types %s" % (lid, l["types"]))
            ck(len(l["signs"]) == 1, "road lanelet %d: %d signs" % (lid, len(l["signs"])))

        for s in l["succ"]:
            if s not in L:
                continue  # reported above
            ck(lid in L[s]["pred"], "lanelet %d -> %d: %d does not list %d as predecessor"
               % (lid, s, s, lid))
            ck(l["left"][-1] == L[s]["left"][0] and l["right"][-1] == L[s]["right"][0],
               "lanelet %d -> %d: end and start points differ" % (lid, s))
        for p in l["pred"]:
            if p not in L:
                continue
            ck(lid in L[p]["succ"], "lanelet %d <- %d: %d does not list %d as successor"
               % (lid, p, p, lid))

        for side, el in (("Left", l["adj_left"]), ("Right", l["adj_right"])):
            if el is None:
                continue
            o, d = int(el.get("ref")), el.get("drivingDir")
            if o not in L:
                continue
            ck(d in ("same", "opposite"), "lanelet %d: drivingDir %s" % (lid, d))
            mine = l["left"] if side == "Left" else l["right"]
            if d == "opposite":
                theirs = L[o]["left"] if side == "Left" else L[o]["right"]
                ck(mine == theirs[::-1], "lanelet %d adjacent%s %d: bounds not shared"
                   % (lid, side, o))
                back = L[o]["adj_left"] if side == "Left" else L[o]["adj_right"]
            else:
                theirs = L[o]["right"] if side == "Left" else L[o]["left"]
                ck(mine == theirs, "lanelet %d adjacent%s %d: bounds not shared"
                   % (lid, side, o))
                back = L[o]["adj_right"] if side == "Left" else L[o]["adj_left"]
            ck(back is not None and int(back.get("ref")) == lid and back.get("drivingDir") == d,
               "lanelet %d adjacent%s %d is not returned" % (lid, side, o))

    # no near misses: points of different bounds are identical or clearly apart
    buckets = {}
    for lid, l in L.items():
        for p in l["left"] + l["right"]:
            buckets.setdefault((round(p[0] * 20), round(p[1] * 20)), set()).add(p)
    near_miss = set()
    for (bx, by), pts in buckets.items():
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for q in buckets.get((bx + dx, by + dy), ()):
                    for p in pts:
                        if p != q and dist(p, q) < 0.01:
                            near_miss.add(tuple(sorted((p, q))))
    ck(not near_miss, "points closer than 1 cm but not identical: %s" % sorted(near_miss)[:3])

    # boundaries shared between sidewalks and roads: (a, bound, b, bound, reversed)
    for a, ba, b, bb, reverse in ((13, "right", 2, "right", True), (14, "right", 10, "right", True),
                                  (15, "right", 6, "right", True), (16, "right", 5, "right", True),
                                  (17, "right", 12, "right", True), (18, "right", 4, "right", True),
                                  (19, "left", 1, "right", False), (20, "left", 7, "right", False),
                                  (21, "left", 3, "right", False)):
        other = L[b][bb][::-1] if reverse else L[b][bb]
        ck(L[a][ba] == other, "sidewalk %d does not share its %s bound with lanelet %d"
           % (a, ba, b))

    # the left turn eastbound -> north: lanelet 9 from lanelet 1 into lanelet 5
    lt = L[9]
    ck(lt["pred"] == [1] and lt["succ"] == [5], "left turn 9: pred %s succ %s"
       % (lt["pred"], lt["succ"]))
    ck(lt["left"][0] == L[1]["left"][-1] == (-J, 0.0) and
       lt["right"][0] == L[1]["right"][-1] == (-J, -W), "left turn 9: does not start at x=-7")
    ck(lt["left"][-1] == L[5]["left"][0] == (0.0, J) and
       lt["right"][-1] == L[5]["right"][0] == (W, J), "left turn 9: does not end at y=7")
    for bound, r in ((lt["left"], 7.0), (lt["right"], 10.5)):
        ck(all(abs(dist(p, C_W) - r) < 2e-4 for p in bound), "left turn 9: not an arc r=%s" % r)
        ck(max(dist(bound[i], bound[i + 1]) for i in range(len(bound) - 1)) <= 1.0,
           "left turn 9: arc r=%s sampled coarser than 1 m" % r)
    for lid, c in ((10, C_W), (11, C_E), (12, C_E)):
        for bound in (L[lid]["left"], L[lid]["right"]):
            rr = [dist(p, c) for p in bound]
            ck(max(rr) - min(rr) < 2e-4, "turn %d: bound is not a circular arc" % lid)

    # traffic signs: 274 at 50 km/h
    for s in root.findall("trafficSign"):
        ck(s.findtext("trafficSignElement/trafficSignID") == "274" and
           float(s.findtext("trafficSignElement/additionalValue")) == SPEED_LIMIT,
           "sign %s is not 274 / %s" % (s.get("id"), SPEED_LIMIT))

    def poly(lid):
        return L[lid]["left"] + L[lid]["right"][::-1]

    roads = [lid for lid in L if ROAD in L[lid]["types"]]
    walks = [lid for lid in L if SIDEWALK in L[lid]["types"]]

    # static obstacles
    statics = {int(e.get("id")): e for e in root.findall("staticObstacle")}
    boxes = {}
    for oid, e in statics.items():
        boxes[oid] = dict(center=(num(e, "initialState/position/point/x"),
                                  num(e, "initialState/position/point/y")),
                          length=num(e, "shape/rectangle/length"),
                          width=num(e, "shape/rectangle/width"),
                          orientation=num(e, "initialState/orientation/exact"))
    ck(statics[TRUCK_ID].findtext("type") == "truck", "obstacle %d is not a truck" % TRUCK_ID)
    ck(statics[BUILDING_ID].findtext("type") == "building",
       "obstacle %d is not a building" % BUILDING_ID)
    for oid, box in boxes.items():
        hit = [lid for lid in (roads if oid == TRUCK_ID else L)
               if any(inside(poly(lid), p) for p in box_samples(**box))]
        ck(not hit, "obstacle %d stands on lanelets %s" % (oid, hit))
    # what the truck hides from the ego at x = -30 on the eastbound lane
    viewer = (-30.0, -W / 2)
    hidden = [y / 2 for y in range(int(2 * J), int(2 * Y_END) + 1)
              if segment_hits_box(viewer, (-W / 2, y / 2), **boxes[TRUCK_ID])]
    ck(hidden and hidden[0] <= 8.0, "the truck does not hide the side road from %s" % (viewer,))

    # dynamic obstacles
    dyn = {int(e.get("id")): e for e in root.findall("dynamicObstacle")}

    def states(e):
        out = []
        for s in [e.find("initialState")] + e.findall("trajectory/state"):
            out.append((int(s.findtext("time/exact")),
                        (num(s, "position/point/x"), num(s, "position/point/y")),
                        num(s, "orientation/exact"), num(s, "velocity/exact")))
        return out

    car = states(dyn[CAR_ID])
    ck([s[0] for s in car] == list(range(STEPS + 1)), "car: time steps are not 0..%d" % STEPS)
    ck(all(inside(poly(4), s[1]) or inside(poly(8), s[1]) or inside(poly(2), s[1])
           for s in car), "car: leaves the westbound lane")
    ck(all(s[1][1] == W / 2 and abs(s[2] - math.pi) < 1e-4 for s in car),
       "car: not straight along the westbound lane centre")
    ck(any(inside(poly(8), s[1]) for s in car) and car[-1][1][0] < -J,
       "car: does not pass through the junction")
    ck(all(abs(dist(car[i][1], car[i + 1][1]) - CAR_V * DT) < 1e-3 for i in range(STEPS)),
       "car: speed is not %s m/s" % CAR_V)
    ck(dyn[CAR_ID].findtext("type") == "car", "obstacle %d is not a car" % CAR_ID)

    ped = states(dyn[PED_ID])
    radius = num(dyn[PED_ID], "shape/circle/radius")
    ck([s[0] for s in ped] == list(range(STEPS + 1)), "pedestrian: time steps are not 0..%d"
       % STEPS)
    ck(all(all(inside(poly(13), (s[1][0] + dx, s[1][1] + dy))
               for dx, dy in ((radius, 0), (-radius, 0), (0, radius), (0, -radius)))
           for s in ped), "pedestrian: leaves the north-west sidewalk")
    ck(all(abs(dist(ped[i][1], ped[i + 1][1]) - PED_V * DT) < 1e-3 for i in range(STEPS)),
       "pedestrian: speed is not %s m/s" % PED_V)
    ck(not any(segment_hits_box(s[1], s[1], **boxes[TRUCK_ID]) for s in ped),
       "pedestrian: walks through the truck")
    ck(dyn[PED_ID].findtext("type") == "pedestrian", "obstacle %d is not a pedestrian" % PED_ID)

    # planning problem
    pp = root.find("planningProblem")
    ck(int(pp.get("id")) == PLANNING_PROBLEM_ID, "planning problem id %s" % pp.get("id"))
    ego = (num(pp, "initialState/position/point/x"), num(pp, "initialState/position/point/y"))
    ck(ego == EGO_START and inside(poly(1), ego), "ego does not start on lanelet 1")
    for tag, v in (("velocity", EGO_V), ("orientation", 0), ("time", 0), ("acceleration", 0),
                   ("yawRate", 0), ("slipAngle", 0)):
        ck(num(pp, "initialState/%s/exact" % tag) == v, "ego %s is not %s" % (tag, v))
    g = pp.find("goalState/position/rectangle")
    goal = dict(center=(num(g, "center/x"), num(g, "center/y")), length=num(g, "length"),
                width=num(g, "width"), orientation=num(g, "orientation"))
    ck(all(inside(poly(5), p) for p in box_corners(**goal)),
       "goal rectangle is not inside the northbound lane (lanelet 5)")
    ck(num(pp, "goalState/time/intervalStart") == 0 and
       num(pp, "goalState/time/intervalEnd") == 120, "goal time is not 0..120")

    ck.stop_if_failed(path)

    print("%s: OK (%d bytes, %d lines)" % (path, len(text.encode("utf-8")), text.count("\n")))
    print("  lanelets: %d road (ids %s), %d sidewalk (ids %s); %d references resolved"
          % (len(roads), ",".join(map(str, sorted(roads))), len(walks),
             ",".join(map(str, sorted(walks))), nrefs))
    for lid in sorted(L):
        print("    %2d  %-58s %2d points/bound" % (lid, LANELETS[lid][0], len(L[lid]["left"])))
    print("  signs %s: 274, %s m/s; intersection %d, incomings %s"
          % (sorted(sign_ids), SPEED_LIMIT, INTERSECTION_ID, sorted(INCOMINGS)))
    for oid in sorted(boxes):
        b = boxes[oid]
        print("  static %d %-8s centre (%s, %s) %s x %s m, orientation %s"
              % (oid, statics[oid].findtext("type"), fmt(b["center"][0]), fmt(b["center"][1]),
                 fmt(b["length"]), fmt(b["width"]), fmt(b["orientation"])))
    print("  dynamic %d car        (%s, %s) -> (%s, %s), %s m/s, steps 0..%d"
          % (CAR_ID, fmt(car[0][1][0]), fmt(car[0][1][1]), fmt(car[-1][1][0]),
             fmt(car[-1][1][1]), fmt(CAR_V), STEPS))
    print("  dynamic %d pedestrian (%s, %s) -> (%s, %s), %s m/s, steps 0..%d"
          % (PED_ID, fmt(ped[0][1][0]), fmt(ped[0][1][1]), fmt(ped[-1][1][0]),
             fmt(ped[-1][1][1]), fmt(PED_V), STEPS))
    print("  truck hides the southbound lane centre (x=%s) for y in [%s, %s] from (%s, %s)"
          % (fmt(-W / 2), fmt(hidden[0]), fmt(hidden[-1]), fmt(viewer[0]), fmt(viewer[1])))
    print("  planning problem %d: ego (%s, %s) at %s m/s, goal centre (%s, %s) on lanelet 5"
          % (PLANNING_PROBLEM_ID, fmt(ego[0]), fmt(ego[1]), fmt(EGO_V),
             fmt(goal["center"][0]), fmt(goal["center"][1])))


def validate_or_die(path):
    try:
        validate(path)
    except (ET.ParseError, ValueError, KeyError, AttributeError, TypeError) as e:
        raise SystemExit("%s: validation failed: %s: %s" % (path, type(e).__name__, e))


def main(argv):
    text = build()
    if build() != text:
        raise SystemExit("the generator is not deterministic")
    if argv[1:] == ["--check"]:
        with open(DEFAULT_OUT, encoding="utf-8", newline="") as f:
            if f.read() != text:
                raise SystemExit("%s is not what %s writes; rerun it" % (DEFAULT_OUT, argv[0]))
        validate_or_die(DEFAULT_OUT)
        return
    if len(argv) > 2 or (len(argv) == 2 and argv[1].startswith("-")):
        raise SystemExit("usage: %s [OUT.xml | --check]" % argv[0])
    out = argv[1] if len(argv) == 2 else DEFAULT_OUT
    with open(out, "w", encoding="utf-8", newline="\n") as f:
        f.write(text)
    validate_or_die(out)


if __name__ == "__main__":
    main(sys.argv)
