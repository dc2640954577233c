"""umbra.commonroad_io with stand-ins for commonroad-io's classes.

commonroad-io is not a dependency (nor installed here); the stand-ins below
have the attributes commonroad-io documents for Lanelet / LaneletNetwork
(commonroad.scenario.lanelet), StaticObstacle / DynamicObstacle / ObstacleType
(commonroad.scenario.obstacle), Trajectory (commonroad.scenario.trajectory),
TrajectoryPrediction / SetBasedPrediction / Occupancy
(commonroad.prediction.prediction), Rectangle / Circle / Polygon / ShapeGroup
(commonroad.geometry.shape) and the states' position, orientation, velocity
and time_step. The bundled T-junction is read twice -- by umbra's CommonRoad
reader and, through ElementTree, into stand-ins -- and both must give the
same network, obstacles and phantoms.
"""
import enum
import math
import os
import sys
import types
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import umbra
from umbra import commonroad_io as cio

SRC = os.environ.get("UMBRA_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
TJ = os.path.join(SRC, "samples", "scenarios", "umbra_t_junction.xml")


# --- stand-ins (constructor arguments as in commonroad-io) -------------------

class LaneletType(enum.Enum):
    URBAN = "urban"
    INTERSECTION = "intersection"
    SIDEWALK = "sidewalk"
    CROSSWALK = "crosswalk"
    BUS_LANE = "busLane"
    PARKING = "parking"  # not one of umbra's: read as unknown
    UNKNOWN = "unknown"


class ObstacleType(enum.Enum):
    CAR = "car"
    TRUCK = "truck"
    PEDESTRIAN = "pedestrian"
    BICYCLE = "bicycle"
    BUILDING = "building"
    PARKED_VEHICLE = "parkedVehicle"


class Lanelet:
    def __init__(self, left_vertices, center_vertices, right_vertices, lanelet_id, predecessor=None, successor=None,
                 adjacent_left=None, adjacent_left_same_direction=None, adjacent_right=None,
                 adjacent_right_same_direction=None, lanelet_type=None):
        self.left_vertices = np.asarray(left_vertices, dtype=float)
        self.center_vertices = np.asarray(center_vertices, dtype=float)
        self.right_vertices = np.asarray(right_vertices, dtype=float)
        self.lanelet_id = lanelet_id
        self.predecessor = list(predecessor or [])
        self.successor = list(successor or [])
        self.adj_left = adjacent_left
        self.adj_left_same_direction = adjacent_left_same_direction
        self.adj_right = adjacent_right
        self.adj_right_same_direction = adjacent_right_same_direction
        self.lanelet_type = set(lanelet_type or {LaneletType.URBAN})


class LaneletNetwork:
    def __init__(self):
        self._lanelets = {}

    @property
    def lanelets(self):
        return list(self._lanelets.values())

    def add_lanelet(self, lanelet):
        self._lanelets[lanelet.lanelet_id] = lanelet


class Rectangle:
    def __init__(self, length, width, center=None, orientation=0.0):
        self.length, self.width = length, width
        self.center = np.zeros(2) if center is None else np.asarray(center, dtype=float)
        self.orientation = orientation


class Circle:
    def __init__(self, radius, center=None):
        self.radius = radius
        self.center = np.zeros(2) if center is None else np.asarray(center, dtype=float)


class Polygon:
    def __init__(self, vertices):
        self.vertices = np.asarray(vertices, dtype=float)


class ShapeGroup:
    def __init__(self, shapes):
        self.shapes = shapes


class State:  # InitialState, KSState, PMState, CustomState: attributes only
    def __init__(self, **kw):
        self.__dict__.update(kw)


class Trajectory:
    def __init__(self, initial_time_step, state_list):
        self.initial_time_step, self.state_list = initial_time_step, state_list


class TrajectoryPrediction:
    def __init__(self, trajectory, shape):
        self.trajectory, self.shape = trajectory, shape


class StaticObstacle:
    def __init__(self, obstacle_id, obstacle_type, obstacle_shape, initial_state):
        self.obstacle_id, self.obstacle_type = obstacle_id, obstacle_type
        self.obstacle_shape, self.initial_state = obstacle_shape, initial_state


class DynamicObstacle(StaticObstacle):
    def __init__(self, obstacle_id, obstacle_type, obstacle_shape, initial_state, prediction=None):
        super().__init__(obstacle_id, obstacle_type, obstacle_shape, initial_state)
        self.prediction = prediction


class EnvironmentObstacle:  # a building: no state, its shape in world coordinates
    def __init__(self, obstacle_id, obstacle_type, obstacle_shape):
        self.obstacle_id, self.obstacle_type, self.obstacle_shape = obstacle_id, obstacle_type, obstacle_shape


class Scenario:
    def __init__(self, dt):
        self.dt = dt
        self.lanelet_network = LaneletNetwork()
        self.static_obstacles, self.dynamic_obstacles, self.environment_obstacle = [], [], []


# --- the bundled T-junction as stand-ins ---------------------------------------

def _points(bound):
    return [[float(p.find("x").text), float(p.find("y").text)] for p in bound.findall("point")]


def _value(node, tag):
    n = node.find(tag)
    return None if n is None else float(n.find("exact").text)


def _state(node):
    p = node.find("position/point")
    return State(position=np.array([float(p.find("x").text), float(p.find("y").text)]),
                 orientation=_value(node, "orientation") or 0.0, velocity=_value(node, "velocity") or 0.0,
                 time_step=int(_value(node, "time")))


def _center(node):
    c = node.find("center")
    return None if c is None else [float(c.find("x").text), float(c.find("y").text)]


def _shape(node):
    r, c, p = node.find("shape/rectangle"), node.find("shape/circle"), node.find("shape/polygon")
    if r is not None:
        o = r.find("orientation")
        return Rectangle(float(r.find("length").text), float(r.find("width").text), center=_center(r),
                         orientation=0.0 if o is None else float(o.text))
    if p is not None:
        return Polygon(_points(p))
    return Circle(float(c.find("radius").text), center=_center(c))


def _lanelet(n):
    left, right = _points(n.find("leftBound")), _points(n.find("rightBound"))
    adj = {}
    for tag, side in (("adjacentLeft", "left"), ("adjacentRight", "right")):
        a = n.find(tag)
        if a is not None:
            adj["adjacent_" + side] = int(a.get("ref"))
            adj[f"adjacent_{side}_same_direction"] = a.get("drivingDir", "same") == "same"
    return Lanelet(left, (np.array(left) + np.array(right)) / 2, right, int(n.get("id")),
                   predecessor=[int(p.get("ref")) for p in n.findall("predecessor")],
                   successor=[int(s.get("ref")) for s in n.findall("successor")],
                   lanelet_type={LaneletType(t.text) for t in n.findall("laneletType")}, **adj)


def standin_scenario(path=TJ):
    root = ET.parse(path).getroot()
    sc = Scenario(float(root.get("timeStepSize")))
    for n in root.findall("lanelet"):
        sc.lanelet_network.add_lanelet(_lanelet(n))
    for n in root.findall("staticObstacle"):
        sc.static_obstacles.append(StaticObstacle(int(n.get("id")), ObstacleType(n.find("type").text), _shape(n),
                                                  _state(n.find("initialState"))))
    for n in root.findall("dynamicObstacle"):
        states = [_state(s) for s in n.findall("trajectory/state")]
        shape = _shape(n)
        pred = TrajectoryPrediction(Trajectory(states[0].time_step, states), shape) if states else None
        sc.dynamic_obstacles.append(DynamicObstacle(int(n.get("id")), ObstacleType(n.find("type").text), shape,
                                                    _state(n.find("initialState")), pred))
    return sc


@pytest.fixture(scope="module")
def both():
    return umbra.read_commonroad(TJ), standin_scenario()


# --- tests ----------------------------------------------------------------------

def test_network_equals_the_readers(both):
    sc, cr = both
    net_file = umbra.RoadNetwork(sc)
    net = cio.network_from_commonroad(cr.lanelet_network)
    assert net.lane_ids() == net_file.lane_ids()
    for i in range(net.size):
        assert net.lane_links(i) == net_file.lane_links(i), i
        np.testing.assert_array_equal(net.lane_polygon(i), net_file.lane_polygon(i))
    # A Scenario or a list of lanelets work too.
    assert cio.network_from_commonroad(cr).lane_ids() == net_file.lane_ids()
    assert cio.network_from_commonroad(cr.lanelet_network.lanelets).size == net.size
    # The bundled file's neighbours are all opposite-direction ones.
    links = net.lane_links(net.index_of(1))
    assert links["left"] == net.index_of(2) and links["left_same_direction"] is False


def test_obstacles_equal_the_readers(both):
    sc, cr = both
    slots = cio.obstacle_slots(cr)
    assert len(slots) == sc.obstacle_count == 4
    keys = ("slot", "id", "type", "static", "building", "x", "y", "heading", "length", "width", "velocity")
    for t in (0, 1, 17, 60, sc.last_step(), sc.last_step() + 5):
        mine = cio.obstacles_from_commonroad(cr, t, slots)
        theirs = sc.obstacles_at(t)
        assert [o["id"] for o in mine] == [o["id"] for o in theirs], t
        for a, b in zip(mine, theirs):
            for k in keys:
                assert a[k] == pytest.approx(b[k], abs=1e-12), (t, a["id"], k)
    assert {o["type"] for o in cio.obstacles_from_commonroad(cr, 0)} == {"truck", "car", "pedestrian"}
    assert [o["building"] for o in cio.obstacles_from_commonroad(cr, 0)].count(True) == 1


def test_shape_offsets_equal_the_readers():
    # Rectangle, circle and polygon shapes off their state's centre
    # (tests/data/shape_offsets.xml; test_shape_offsets.py checks the reader).
    path = os.path.join(SRC, "tests", "data", "shape_offsets.xml")
    sc, cr = umbra.read_commonroad(path), standin_scenario(path)
    for t in range(5):
        mine, theirs = cio.obstacles_from_commonroad(cr, t), sc.obstacles_at(t)
        assert [o["id"] for o in mine] == [o["id"] for o in theirs], t
        for a, b in zip(mine, theirs):
            for k in ("slot", "x", "y", "heading", "length", "width", "velocity", "type", "static"):
                assert a[k] == pytest.approx(b[k], abs=1e-12), (t, a["id"], k)


def ego_at(route, s0, v, dt, t):
    x, y, h = route.pose(s0 + v * dt * t)
    return [x, y, h, v]


@pytest.fixture(scope="module")
def driven(both):
    """Both engines after 30 steps: fed by the reader and by the adapter."""
    sc, cr = both
    net = cio.network_from_commonroad(cr.lanelet_network)
    route = umbra.plan_route(net, sc)
    x, y, _, v = sc.initial_state()
    s0 = route.project(x, y)[0]
    slots = cio.obstacle_slots(cr)
    eng = umbra.Engine(net, dt=cr.dt, max_obstacles=len(slots))
    ref = umbra.Engine(umbra.RoadNetwork(sc), dt=sc.dt, max_obstacles=sc.obstacle_count)
    eng.set_reference(route)
    ref.set_reference(route)
    seen = 0
    for t in range(30):
        ego = ego_at(route, s0, v, sc.dt, t)
        r = eng.step(ego, cio.obstacles_from_commonroad(cr, t, slots), step=t)
        rr = ref.step(ego, sc.obstacles_at(t), step=t)
        for k in ("visible_area_m2", "occluded_area_all_m2", "phantoms", "tracked", "visible_obstacles"):
            assert r[k] == rr[k], (t, k)
        seen = max(seen, r["phantoms"])
    assert seen > 0
    return eng, ref


def test_phantoms_match_the_readers_engine(driven):
    eng, ref = driven
    a, b = eng.phantoms(), ref.phantoms()
    assert a and [p["id"] for p in a] == [p["id"] for p in b]
    for p, q in zip(a, b):
        np.testing.assert_array_equal(p["predictions"], q["predictions"])


def rect_of(shape):
    return shape.center[0], shape.center[1], shape.orientation, shape.length, shape.width


def test_phantom_obstacles_follow_the_engines_predictions(driven):
    eng, _ = driven
    agents = eng.phantoms()
    obstacles = cio.phantom_obstacles(eng)
    assert len(obstacles) == len(agents) and eng.last_step == 29
    T = eng.horizon_steps
    for ob, agent in zip(obstacles, agents):
        assert ob.obstacle_id == agent["id"] and ob.phantom == agent["phantom"]
        assert ob.obstacle_role.value == "phantom" and ob.obstacle_role.name == "PHANTOM"
        assert ob.obstacle_role is cio.ObstacleRole.Phantom  # commonroad-io's spelling
        assert ob.obstacle_type.value == agent["type"]
        pred = agent["predictions"]
        assert len(ob.occupancy_set) == T and ob.occupancy_set is ob.prediction.occupancy_set
        assert ob.prediction.initial_time_step == 29 and ob.prediction.final_time_step == 29 + T - 1
        for k, occ in enumerate(ob.occupancy_set):
            assert occ.time_step == 29 + k
            assert ob.occupancy_at_time(29 + k) is occ
            shapes = occ.shape.shapes if pred.shape[0] > 1 else [occ.shape]
            assert len(shapes) == pred.shape[0]
            for j, rect in enumerate(shapes):
                x, y, h, length, width = rect_of(rect)
                assert (x, y, h) == pytest.approx(tuple(pred[j, k, :3]), abs=1e-12)
                assert (length, width) == (agent["length"], agent["width"])
                # The closed outline of the box: its centre is the prediction's.
                v = rect.vertices
                assert v.shape == (5, 2) and np.allclose(v[0], v[4])
                assert np.allclose(v[:4].mean(axis=0), pred[j, k, :2])
        assert ob.occupancy_at_time(28) is None and ob.occupancy_at_time(29 + T) is None
    # At row 0 the occupancy is the agent's body where the engine has it.
    first = obstacles[0].occupancy_set[0].shape
    first = first.shapes[0] if hasattr(first, "shapes") else first
    assert (first.center[0], first.center[1]) == pytest.approx((agents[0]["x"], agents[0]["y"]), abs=1e-9)


def test_phantom_obstacle_options(driven):
    eng, _ = driven
    agents = eng.phantoms()
    only_phantoms = cio.phantom_obstacles(eng, include_tracked=False)
    assert len(only_phantoms) == sum(a["phantom"] for a in agents)
    renumbered = cio.phantom_obstacles(eng, first_id=5000, time_step=100)
    assert [o.obstacle_id for o in renumbered] == list(range(5000, 5000 + len(agents)))
    assert renumbered[0].occupancy_set[0].time_step == 100
    grown = cio.phantom_obstacles(eng, sigmas=2.0)[0].occupancy_set[-1].shape
    grown = grown.shapes[0] if hasattr(grown, "shapes") else grown
    sd = math.sqrt(np.linalg.eigvalsh(agents[0]["covariances"][0, -1]).max())
    assert grown.length == pytest.approx(agents[0]["length"] + 4.0 * sd)


def test_prediction_dicts_shapes(driven):
    eng, _ = driven
    agents = eng.phantoms()
    T = eng.horizon_steps
    preds = cio.prediction_dicts(eng)
    assert list(preds) == [a["id"] for a in agents]
    for a in agents:
        d = preds[a["id"]]
        assert d["pos_list"].shape == (T - 1, 2) and d["cov_list"].shape == (T - 1, 2, 2)
        assert d["orientation_list"].shape == (T - 1,) and d["v_list"].shape == (T - 1,)
        np.testing.assert_array_equal(d["pos_list"], a["predictions"][0, 1:, :2])
        np.testing.assert_array_equal(d["v_list"], a["predictions"][0, 1:, 3])
        # Covariances: symmetric, the variance the predictions list on the diagonal.
        assert np.allclose(d["cov_list"], np.swapaxes(d["cov_list"], 1, 2))
        np.testing.assert_allclose(d["cov_list"][:, 0, 0], a["predictions"][0, 1:, 4])
        assert d["shape"] == {"length": a["length"], "width": a["width"]}
    every = cio.prediction_dicts(eng, all_predictions=True, from_step=0)
    assert len(every) == sum(a["predictions"].shape[0] for a in agents)
    key = (agents[0]["id"], 0)
    assert every[key]["pos_list"].shape == (T, 2)
    assert every[key]["pos_list"][0] == pytest.approx([agents[0]["x"], agents[0]["y"]])


def test_not_stepped_engine_has_no_time_step():
    net = umbra.RoadNetwork.from_lanelets([{"id": 1, "left": [[0, 2], [50, 2]], "right": [[0, -2], [50, -2]]}])
    eng = umbra.Engine(net, max_obstacles=1)
    assert eng.last_step is None
    with pytest.raises(ValueError, match="not stepped"):
        cio.phantom_obstacles(eng)
    eng.step([1, 0, 0, 0], step=7)
    assert eng.last_step == 7 and cio.phantom_obstacles(eng) == [] and cio.prediction_dicts(eng) == {}


# --- a hand-built T-junction: shapes, states, types, neighbours ----------------

def straight(lid, x0, x1, y0, y1, **kw):
    """Eastbound (x0 < x1) or westbound lanelet between y0 (right) and y1 (left), in driving direction."""
    left = [[x0, y1], [x1, y1]]
    right = [[x0, y0], [x1, y0]]
    centre = [[x0, (y0 + y1) / 2], [x1, (y0 + y1) / 2]]
    return Lanelet(left, centre, right, lid, **kw)


def small_t_junction():
    """Main road: two eastbound lanes (1 right, 2 left, same direction) and a
    westbound one (3); a side road north (4) from the junction end of lane 2."""
    sc = Scenario(0.1)
    net = sc.lanelet_network
    net.add_lanelet(straight(1, -40, 0, -3.5, 0, adjacent_left=2, adjacent_left_same_direction=True))
    net.add_lanelet(straight(2, -40, 0, 0, 3.5, adjacent_right=1, adjacent_right_same_direction=True,
                             adjacent_left=3, adjacent_left_same_direction=False, successor=[4],
                             lanelet_type={LaneletType.URBAN, LaneletType.INTERSECTION}))
    net.add_lanelet(straight(3, 0, -40, 7, 3.5, adjacent_left=2, adjacent_left_same_direction=False,
                             lanelet_type={LaneletType.PARKING}))
    side = Lanelet([[-3.5, 3.5], [-3.5, 40]], [[-1.75, 3.5], [-1.75, 40]], [[0, 3.5], [0, 40]], 4, predecessor=[2])
    net.add_lanelet(side)
    return sc


def test_small_network_types_and_neighbours():
    sc = small_t_junction()
    dicts = {d["id"]: d for d in cio.lanelet_dicts(sc.lanelet_network)}
    assert dicts[2]["type"] == ["intersection", "urban"] and dicts[3]["type"] == ["unknown"]
    assert dicts[1]["adj_left"] == 2 and dicts[1]["adj_left_same_direction"] is True
    assert "adj_right" not in dicts[1]
    net = cio.network_from_commonroad(sc.lanelet_network)
    links = net.lane_links(net.index_of(2))
    assert links["right"] == net.index_of(1) and links["right_same_direction"]
    assert links["left"] == net.index_of(3) and not links["left_same_direction"]
    assert links["types"] == ["intersection", "urban"]
    # The side road is reached from lane 1 by a lane change to 2.
    route = umbra.plan_route(net, (-35, -1.75, 0.0), goal_lanelets=[4])
    assert [net.lane_ids()[i] for i in route.lanes] == [1, 2, 4] and route.reaches_goal


def test_shapes_states_and_presence():
    sc = small_t_junction()
    heading = 0.4
    sc.static_obstacles.append(StaticObstacle(
        30, ObstacleType.PARKED_VEHICLE, Rectangle(4.0, 2.0, center=[1.0, 0.5], orientation=0.2),
        State(position=np.array([-10.0, 5.0]), orientation=heading, time_step=0)))
    sc.static_obstacles.append(StaticObstacle(
        10, ObstacleType.BUILDING, Polygon([[0, 0], [6, 0], [6, 3], [0, 3]]),
        State(position=np.array([5.0, 10.0]), orientation=0.0, time_step=0)))
    states = [State(position=np.array([-30.0 + 1.2 * k, -1.75]), orientation=0.0, velocity=12.0, time_step=k)
              for k in range(3, 8)]
    sc.dynamic_obstacles.append(DynamicObstacle(
        20, ObstacleType.BICYCLE, ShapeGroup([Circle(0.5, center=[0.2, 0.0]), Rectangle(9, 9)]),
        State(position=np.array([-31.2, -1.75]), orientation=0.0, velocity=12.0, time_step=2),
        TrajectoryPrediction(Trajectory(3, states), None)))
    # A point-mass state: velocity and velocity_y give heading and speed.
    sc.dynamic_obstacles.append(DynamicObstacle(
        40, ObstacleType.PEDESTRIAN, Circle(0.3),
        State(position=np.array([-5.0, -6.0]), velocity=0.0, velocity_y=1.4, time_step=0)))
    # A static obstacle from step 4 on; a building as an environment obstacle.
    sc.static_obstacles.append(StaticObstacle(
        35, ObstacleType.TRUCK, Rectangle(9.0, 2.5), State(position=np.array([-20.0, 5.25]), orientation=0.0,
                                                           time_step=4)))
    sc.environment_obstacle.append(EnvironmentObstacle(
        50, ObstacleType.BUILDING, Polygon([[10, 10], [20, 10], [20, 16], [10, 16]])))
    slots = cio.obstacle_slots(sc)
    assert slots == {10: 0, 20: 1, 30: 2, 35: 3, 40: 4, 50: 5}
    at = {t: {o["id"]: o for o in cio.obstacles_from_commonroad(sc, t)} for t in (0, 2, 5, 7, 8)}
    assert set(at[0]) == {10, 30, 40, 50} and set(at[2]) == {10, 20, 30, 50}
    assert set(at[5]) == {10, 20, 30, 35, 50} and set(at[8]) == {10, 30, 35, 50}
    env = at[0][50]
    assert env["building"] and env["static"] and env["velocity"] == 0
    assert (env["x"], env["y"], env["heading"], env["length"], env["width"]) == (15, 13, 0, 10, 6)
    assert at[5][35]["type"] == "truck"
    truck = at[0][30]
    c, s = math.cos(heading), math.sin(heading)
    assert (truck["x"], truck["y"]) == pytest.approx((-10 + c * 1.0 - s * 0.5, 5 + s * 1.0 + c * 0.5))
    assert (truck["heading"], truck["length"], truck["width"]) == pytest.approx((heading + 0.2, 4.0, 2.0))
    assert truck["type"] == "car" and truck["static"] and not truck["building"]
    house = at[0][10]
    assert house["building"] and house["type"] == "car"
    assert (house["x"], house["y"], house["length"], house["width"]) == pytest.approx((8.0, 11.5, 6.0, 3.0))
    bike = at[5][20]
    assert bike["type"] == "bicycle" and not bike["static"] and bike["slot"] == 1
    assert (bike["x"], bike["length"], bike["velocity"]) == pytest.approx((-30 + 1.2 * 5 + 0.2, 1.0, 12.0))
    walker = at[0][40]
    assert walker["heading"] == pytest.approx(math.pi / 2) and walker["velocity"] == pytest.approx(1.4)
    assert cio.ego_from_state(State(position=[1.0, 2.0], orientation=0.5, velocity=3.0)) == [1.0, 2.0, 0.5, 3.0]
    # The dicts go straight into Engine.step.
    net = cio.network_from_commonroad(sc)
    eng = umbra.Engine(net, max_obstacles=len(slots))
    r = eng.step([-35, -1.75, 0, 5], cio.obstacles_from_commonroad(sc, 5, slots), step=5)
    assert r["visible_area_m2"] > 0
    assert {o["id"] for o in eng.observations()} == {10, 20, 30, 35, 50}


ENV_XML = """<?xml version="1.0" encoding="UTF-8"?>
<commonRoad timeStepSize="0.1" commonRoadVersion="2020a" author="umbra" affiliation="umbra tests"
            source="tests/python/test_commonroad_io.py" benchmarkID="ZAM_Env-1_1_T-1" date="2025-01-01">
  <location><geoNameId>-999</geoNameId><gpsLatitude>999</gpsLatitude><gpsLongitude>999</gpsLongitude></location>
  <scenarioTags><urban/></scenarioTags>
  <lanelet id="1">
    <leftBound><point><x>0</x><y>0</y></point><point><x>60</x><y>0</y></point></leftBound>
    <rightBound><point><x>0</x><y>-3.5</y></point><point><x>60</x><y>-3.5</y></point></rightBound>
    <laneletType>urban</laneletType>
  </lanelet>
  <staticObstacle id="35">
    <type>truck</type>
    <shape><rectangle><length>9</length><width>2.5</width></rectangle></shape>
    <initialState>
      <position><point><x>20</x><y>-1.75</y></point></position>
      <orientation><exact>0.1</exact></orientation><time><exact>4</exact></time>
    </initialState>
  </staticObstacle>
  <environmentObstacle id="50">
    <type>building</type>
    <shape><polygon><point><x>10</x><y>10</y></point><point><x>20</x><y>10</y></point>
      <point><x>20</x><y>16</y></point><point><x>10</x><y>16</y></point></polygon></shape>
  </environmentObstacle>
</commonRoad>
"""


def test_environment_and_late_static_obstacles_equal_the_readers(tmp_path):
    path = tmp_path / "env.xml"
    path.write_text(ENV_XML)
    sc = umbra.read_commonroad(str(path))
    cr = Scenario(0.1)
    cr.static_obstacles.append(StaticObstacle(35, ObstacleType.TRUCK, Rectangle(9.0, 2.5), State(
        position=np.array([20.0, -1.75]), orientation=0.1, time_step=4)))
    cr.environment_obstacle.append(EnvironmentObstacle(
        50, ObstacleType.BUILDING, Polygon([[10, 10], [20, 10], [20, 16], [10, 16]])))
    for t in range(7):
        mine, theirs = cio.obstacles_from_commonroad(cr, t), sc.obstacles_at(t)
        assert [o["id"] for o in mine] == [o["id"] for o in theirs], t
        for a, b in zip(mine, theirs):
            for k in ("slot", "x", "y", "heading", "length", "width", "velocity", "type", "static", "building"):
                assert a[k] == pytest.approx(b[k], abs=1e-12), (t, a["id"], k)
    assert [o["id"] for o in cio.obstacles_from_commonroad(cr, 3)] == [50]


def test_as_commonroad_builds_commonroads_classes(driven, monkeypatch):
    """as_commonroad=True calls commonroad-io's constructors as documented;
    here a fake commonroad package records them (commonroad-io is absent)."""
    eng, _ = driven
    calls = []

    def recorder(name, fields):
        def init(self, *args):
            calls.append(name)
            for f, a in zip(fields, args):
                setattr(self, f, a)
        return type(name, (), {"__init__": init})

    mods = {
        "commonroad": types.ModuleType("commonroad"),
        "commonroad.geometry": types.ModuleType("commonroad.geometry"),
        "commonroad.geometry.shape": types.ModuleType("commonroad.geometry.shape"),
        "commonroad.prediction": types.ModuleType("commonroad.prediction"),
        "commonroad.prediction.prediction": types.ModuleType("commonroad.prediction.prediction"),
        "commonroad.scenario": types.ModuleType("commonroad.scenario"),
        "commonroad.scenario.obstacle": types.ModuleType("commonroad.scenario.obstacle"),
    }
    mods["commonroad.geometry.shape"].Rectangle = recorder("Rectangle", ["length", "width", "center", "orientation"])
    mods["commonroad.geometry.shape"].ShapeGroup = recorder("ShapeGroup", ["shapes"])
    mods["commonroad.prediction.prediction"].Occupancy = recorder("Occupancy", ["time_step", "shape"])
    mods["commonroad.prediction.prediction"].SetBasedPrediction = recorder(
        "SetBasedPrediction", ["initial_time_step", "occupancy_set"])
    mods["commonroad.scenario.obstacle"].PhantomObstacle = recorder("PhantomObstacle", ["obstacle_id", "prediction"])
    for name, mod in mods.items():
        monkeypatch.setitem(sys.modules, name, mod)
    obstacles = cio.phantom_obstacles(eng, as_commonroad=True)
    plain = cio.phantom_obstacles(eng)
    assert type(obstacles[0]).__name__ == "PhantomObstacle" and "PhantomObstacle" in calls
    assert [o.obstacle_id for o in obstacles] == [o.obstacle_id for o in plain]
    occ, ref = obstacles[0].prediction.occupancy_set[3], plain[0].occupancy_set[3]
    assert occ.time_step == ref.time_step
    shape, ref_shape = occ.shape, ref.shape
    if hasattr(ref_shape, "shapes"):
        shape, ref_shape = shape.shapes[0], ref_shape.shapes[0]
    assert rect_of(shape) == pytest.approx(rect_of(ref_shape))
