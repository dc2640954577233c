"""RoadNetwork.from_lanelets with left/right neighbours: the same network and
routes as the CommonRoad reader gives for the same lanelets in a file
(adjacentLeft/adjacentRight with drivingDir), so a route can change lanes.
"""
import pytest

import umbra

# Two eastbound lanes side by side (1 right, 2 left) over 0..60 m, each
# continued by one lanelet to 120 m (1 -> 3, 2 -> 4); lane 5 is westbound,
# left of 2 (an opposite-direction neighbour).
LANES = {
    1: ((0, 60), (-3.5, 0.0), [3]),
    2: ((0, 60), (0.0, 3.5), [4]),
    3: ((60, 120), (-3.5, 0.0), []),
    4: ((60, 120), (0.0, 3.5), []),
}
NEIGHBOURS = {  # id: (left, left same direction, right, right same direction)
    1: (2, True, None, None),
    2: (5, False, 1, True),
    3: (4, True, None, None),
    4: (None, None, 3, True),
    5: (2, False, None, None),
}


def bounds(lid):
    if lid == 5:  # westbound: bounds run from x = 60 to 0, its left is at y = 3.5
        return [[60, 3.5], [30, 3.5], [0, 3.5]], [[60, 7.0], [30, 7.0], [0, 7.0]]
    (x0, x1), (yr, yl) = LANES[lid][0], LANES[lid][1]
    xm = (x0 + x1) / 2
    return [[x0, yl], [xm, yl], [x1, yl]], [[x0, yr], [xm, yr], [x1, yr]]


def lanelet_dicts(neighbours=True):
    out = []
    for lid in (1, 2, 3, 4, 5):
        left, right = bounds(lid)
        d = {"id": lid, "left": left, "right": right, "successors": LANES[lid][2] if lid in LANES else []}
        if neighbours:
            al, als, ar, ars = NEIGHBOURS[lid]
            d.update(adj_left=al, adj_left_same_direction=als, adj_right=ar, adj_right_same_direction=ars)
        out.append(d)
    return out


def xml_points(pts):
    return "".join(f"<point><x>{x}</x><y>{y}</y></point>" for x, y in pts)


def scenario_xml(goal_lanelet):
    """The same lanelets as a CommonRoad 2020a file; the ego starts on lane 1
    and its goal is a rectangle in the middle of `goal_lanelet`."""
    parts = []
    for lid in (1, 2, 3, 4, 5):
        left, right = bounds(lid)
        links = "".join(f'<successor ref="{s}"/>' for s in (LANES[lid][2] if lid in LANES else []))
        al, als, ar, ars = NEIGHBOURS[lid]
        if al is not None:
            links += f'<adjacentLeft ref="{al}" drivingDir="{"same" if als else "opposite"}"/>'
        if ar is not None:
            links += f'<adjacentRight ref="{ar}" drivingDir="{"same" if ars else "opposite"}"/>'
        parts.append(f'<lanelet id="{lid}"><leftBound>{xml_points(left)}</leftBound>'
                     f'<rightBound>{xml_points(right)}</rightBound>{links}<laneletType>urban</laneletType></lanelet>')
    gx, gy = goal_point(goal_lanelet)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<commonRoad timeStepSize="0.1" commonRoadVersion="2020a" author="umbra" affiliation="umbra tests"
            source="tests/python/test_lanelets.py" benchmarkID="ZAM_Lanes-1_1_T-1" date="2025-01-01">
  <location><geoNameId>-999</geoNameId><gpsLatitude>999</gpsLatitude><gpsLongitude>999</gpsLongitude></location>
  <scenarioTags><urban/></scenarioTags>
  {''.join(parts)}
  <planningProblem id="100">
    <initialState>
      <position><point><x>5</x><y>-1.75</y></point></position>
      <velocity><exact>10</exact></velocity><orientation><exact>0</exact></orientation>
      <yawRate><exact>0</exact></yawRate><slipAngle><exact>0</exact></slipAngle>
      <time><exact>0</exact></time><acceleration><exact>0</exact></acceleration>
    </initialState>
    <goalState>
      <time><intervalStart>0</intervalStart><intervalEnd>200</intervalEnd></time>
      <position><rectangle><length>10</length><width>3</width><orientation>0</orientation>
        <center><x>{gx}</x><y>{gy}</y></center></rectangle></position>
    </goalState>
  </planningProblem>
</commonRoad>
"""


def goal_point(lid):
    if lid == 5:
        return 30.0, 5.25
    (x0, x1), (yr, yl) = LANES[lid][0], LANES[lid][1]
    return (x0 + x1) / 2, (yr + yl) / 2


def read(tmp_path, goal_lanelet):
    path = tmp_path / f"lanes_{goal_lanelet}.xml"
    path.write_text(scenario_xml(goal_lanelet))
    sc = umbra.read_commonroad(str(path))
    assert not sc.warnings, sc.warnings
    return sc


def ids(net, route):
    return [net.lane_ids()[i] for i in route.lanes]


def test_links_equal_the_readers(tmp_path):
    sc = read(tmp_path, 4)
    from_file = umbra.RoadNetwork(sc)
    from_dicts = umbra.RoadNetwork.from_lanelets(lanelet_dicts())
    assert from_dicts.lane_ids() == from_file.lane_ids()
    for i in range(from_dicts.size):
        assert from_dicts.lane_links(i) == from_file.lane_links(i), i
    links = from_dicts.lane_links(from_dicts.index_of(2))
    assert links["left"] == from_dicts.index_of(5) and links["left_same_direction"] is False
    assert links["right"] == from_dicts.index_of(1) and links["right_same_direction"] is True
    assert from_dicts.lane_links(from_dicts.index_of(3))["left"] == from_dicts.index_of(4)
    # A link on one side suffices for successors; neighbours are taken as given.
    assert from_dicts.lane_links(from_dicts.index_of(3))["predecessors"] == [from_dicts.index_of(1)]


def test_route_between_parallel_lanes_changes_lane(tmp_path):
    sc = read(tmp_path, 4)
    from_file = umbra.RoadNetwork(sc)
    file_route = umbra.plan_route(from_file, sc)
    assert ids(from_file, file_route) == [1, 2, 4] and file_route.reaches_goal
    net = umbra.RoadNetwork.from_lanelets(lanelet_dicts())
    # The same planning problem, given in Python: start pose and goal point.
    route = umbra.plan_route(net, (5.0, -1.75, 0.0), goal=goal_point(4))
    assert ids(net, route) == [1, 2, 4] and route.reaches_goal
    assert route.points.tolist() == file_route.points.tolist()
    # The reference path moves from the right lane's centre to the left one's.
    assert route.pose(1.0)[1] == pytest.approx(-1.75, abs=0.05)
    assert route.pose(route.length - 1.0)[1] == pytest.approx(1.75, abs=0.05)
    # By goal lanelet id, the same route.
    assert ids(net, umbra.plan_route(net, (5.0, -1.75, 0.0), goal_lanelets=[4])) == [1, 2, 4]
    # Without neighbours there is no way to lane 4.
    no_adj = umbra.RoadNetwork.from_lanelets(lanelet_dicts(neighbours=False))
    assert no_adj.lane_links(no_adj.index_of(1))["left"] is None
    # No route reaches the goal: the straightest chain instead, with a warning.
    fallback = umbra.plan_route(no_adj, (5.0, -1.75, 0.0), goal=goal_point(4))
    assert not fallback.reaches_goal and "no route" in fallback.warning
    assert ids(no_adj, fallback) == [1, 3]
    # Without a goal: the straightest successor chain.
    open_route = umbra.plan_route(net, (5.0, -1.75, 0.0))
    assert ids(net, open_route) == [1, 3] and not open_route.reaches_goal


def test_opposite_neighbour_is_not_a_lane_change(tmp_path):
    sc = read(tmp_path, 5)
    from_file = umbra.plan_route(umbra.RoadNetwork(sc), sc)
    assert not from_file.reaches_goal and "no route" in from_file.warning
    net = umbra.RoadNetwork.from_lanelets(lanelet_dicts())
    route = umbra.plan_route(net, (5.0, -1.75, 0.0), goal=goal_point(5))
    assert not route.reaches_goal and route.warning.startswith("plan_route")
    assert 5 not in ids(net, route)


def test_bad_neighbours_and_types():
    base = lanelet_dicts()
    bad = [dict(d) for d in base]
    bad[0]["adj_left"] = 99
    with pytest.raises(umbra.InputError, match="lanelet 1: left neighbour 99 is not a lanelet"):
        umbra.RoadNetwork.from_lanelets(bad)
    typed = [dict(d) for d in base]
    typed[0]["type"] = ["urban", "intersection"]
    typed[1]["type"] = "sidewalk"
    net = umbra.RoadNetwork.from_lanelets(typed)
    assert net.lane_links(0)["types"] == ["urban", "intersection"]
    assert net.lane_links(1)["walkable"] is True and net.lane_links(1)["types"] == ["sidewalk"]
    typed[2]["type"] = "motorway"
    with pytest.raises(ValueError, match="unknown lanelet type 'motorway'"):
        umbra.RoadNetwork.from_lanelets(typed)
    with pytest.raises(ValueError, match="start must be"):
        umbra.plan_route(net, (1.0,))
    with pytest.raises(IndexError):
        net.lane_links(net.size)
    assert net.index_of(12345) is None
