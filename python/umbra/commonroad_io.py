"""commonroad-io objects in, umbra's phantoms out; duck-typed.

umbra does not depend on commonroad-io: every function here reads only the
attributes commonroad-io documents, so its own objects work, and so do
stand-ins with the same attributes.

In:

- :func:`network_from_commonroad` -- a ``LaneletNetwork`` (or a ``Scenario``,
  or an iterable of ``Lanelet``) as an :class:`umbra.RoadNetwork`:
  ``lanelet_id``, ``left_vertices``, ``right_vertices``, ``successor``,
  ``predecessor``, ``adj_left``/``adj_right`` with
  ``adj_left_same_direction``/``adj_right_same_direction``, ``lanelet_type``
  (a set of ``LaneletType``; their ``.value`` names).
- :func:`obstacles_from_commonroad` -- a ``Scenario``'s ``dynamic_obstacles``,
  ``static_obstacles`` and ``environment_obstacle`` at one time step as the
  obstacle dicts :meth:`umbra.Engine.step` takes: ``obstacle_id``,
  ``obstacle_type`` (``.value``), ``obstacle_shape`` (``Rectangle`` length,
  width, center, orientation; ``Circle`` radius, center; ``Polygon``
  vertices; ``ShapeGroup`` shapes: the first), ``initial_state`` and
  ``prediction.trajectory.state_list`` (``time_step``, ``position``,
  ``orientation``, ``velocity``). Shapes become boxes with umbra's rule
  (umbra/geometry.hpp ``obstacle_box``, what :meth:`umbra.Scenario.obstacles_at`
  does for files): a rectangle is its own box, a circle the square around it,
  a polygon its bounding box in the obstacle's frame; a shape's center and
  orientation are offsets in the obstacle's frame.
- :func:`ego_from_state` -- a state (e.g. a planning problem's
  ``initial_state``) as the ego list ``[x, y, orientation, velocity]``.

Out, from :meth:`umbra.Engine.phantoms` after a step:

- :func:`phantom_obstacles` -- objects shaped like commonroad-io's
  ``PhantomObstacle``: ``obstacle_id``, ``obstacle_role`` (``PHANTOM``),
  ``obstacle_type``, ``prediction`` (a set-based prediction:
  ``initial_time_step``, ``final_time_step``, ``occupancy_set``,
  ``occupancy_at_time_step(t)``), ``occupancy_set`` (the same list) and
  ``occupancy_at_time(t)``; each ``Occupancy`` has ``time_step`` and
  ``shape`` (a ``Rectangle`` per prediction: the agent's length and width at
  the predicted centre and heading; several predictions: a ``ShapeGroup``).
  With ``as_commonroad=True`` the real commonroad-io classes are built
  instead (commonroad-io must then be installed).
- :func:`prediction_dicts` -- Frenetix-style predictions
  ``{agent_id: {'pos_list': N x 2, 'cov_list': N x 2 x 2,
  'orientation_list': N, 'v_list': N, 'shape': {'length', 'width'}}}``.

Time: the engine's predictions have ``Engine.horizon_steps`` rows at the
engine's ``dt``, row 0 at the step itself; occupancies and prediction rows
are numbered in time steps of that ``dt`` from the step's time index (the
``step`` given to :meth:`umbra.Engine.step`).
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np

from . import _umbra

__all__ = [
    "Circle",
    "ObstacleRole",
    "ObstacleType",
    "Occupancy",
    "PhantomObstacle",
    "Rectangle",
    "SetBasedPrediction",
    "ShapeGroup",
    "ego_from_state",
    "lanelet_dicts",
    "network_from_commonroad",
    "obstacle_slots",
    "obstacles_from_commonroad",
    "phantom_obstacles",
    "prediction_dicts",
]

# umbra's lanelet type names (umbra.RoadNetwork.from_lanelets); others
# (commonroad-io's border, parking, restricted, ...) are read as 'unknown', as
# the CommonRoad reader reads them.
_LANELET_TYPES = {
    "urban", "country", "highway", "interstate", "intersection", "sidewalk", "crosswalk", "busLane",
    "bicycleLane", "driveWay", "mainCarriageWay", "accessRamp", "exitRamp", "shoulder", "busStop", "unknown",
}
_LANELET_TYPES_LOWER = {t.lower(): t for t in _LANELET_TYPES}
# Obstacle types the engine models; every other CommonRoad type is a car, as
# the CommonRoad reader's obstacles are (umbra/safety.hpp agent_type_of).
_AGENT_TYPES = {"pedestrian", "bicycle", "truck", "bus", "motorcycle"}


class ObstacleRole(enum.Enum):
    """commonroad-io's ``ObstacleRole`` values (``Phantom`` is its spelling of ``PHANTOM``)."""

    STATIC = "static"
    DYNAMIC = "dynamic"
    ENVIRONMENT = "environment"
    PHANTOM = "phantom"
    Phantom = "phantom"  # an alias: commonroad-io's member name


class ObstacleType(enum.Enum):
    """commonroad-io's ``ObstacleType`` values."""

    UNKNOWN = "unknown"
    CAR = "car"
    TRUCK = "truck"
    BUS = "bus"
    BICYCLE = "bicycle"
    PEDESTRIAN = "pedestrian"
    PRIORITY_VEHICLE = "priorityVehicle"
    PARKED_VEHICLE = "parkedVehicle"
    CONSTRUCTION_ZONE = "constructionZone"
    TRAIN = "train"
    ROAD_BOUNDARY = "roadBoundary"
    MOTORCYCLE = "motorcycle"
    TAXI = "taxi"
    BUILDING = "building"
    PILLAR = "pillar"
    MEDIAN_STRIP = "median_strip"


@dataclass
class Rectangle:
    """A rectangle like commonroad-io's: ``length`` along ``orientation``, ``width`` across, at ``center``."""

    length: float
    width: float
    center: np.ndarray = field(default_factory=lambda: np.zeros(2))
    orientation: float = 0.0

    @property
    def vertices(self) -> np.ndarray:
        """The corners, 5 x 2, closed (the first repeated last), as commonroad-io lists them."""
        c, s = math.cos(self.orientation), math.sin(self.orientation)
        hl, hw = 0.5 * self.length, 0.5 * self.width
        local = np.array([[-hl, -hw], [-hl, hw], [hl, hw], [hl, -hw], [-hl, -hw]])
        rot = np.array([[c, -s], [s, c]])
        return local @ rot.T + np.asarray(self.center, dtype=float)


@dataclass
class Circle:
    """A circle like commonroad-io's."""

    radius: float
    center: np.ndarray = field(default_factory=lambda: np.zeros(2))


@dataclass
class ShapeGroup:
    """Several shapes, like commonroad-io's ``ShapeGroup``."""

    shapes: List[Any]


@dataclass
class Occupancy:
    """Where an obstacle may be at one time step, like commonroad-io's ``Occupancy``."""

    time_step: int
    shape: Any


@dataclass
class SetBasedPrediction:
    """An occupancy per time step, like commonroad-io's ``SetBasedPrediction``."""

    initial_time_step: int
    occupancy_set: List[Occupancy]

    @property
    def final_time_step(self) -> int:
        """The last time step with an occupancy."""
        return self.occupancy_set[-1].time_step if self.occupancy_set else self.initial_time_step

    def occupancy_at_time_step(self, time_step: int) -> Optional[Occupancy]:
        """The occupancy at a time step, or None outside the prediction."""
        k = time_step - self.initial_time_step
        if 0 <= k < len(self.occupancy_set) and self.occupancy_set[k].time_step == time_step:
            return self.occupancy_set[k]
        return next((o for o in self.occupancy_set if o.time_step == time_step), None)


@dataclass
class PhantomObstacle:
    """A hidden road user, shaped like commonroad-io's ``PhantomObstacle``.

    ``phantom`` is False for an obstacle tracked out of sight (its
    ``obstacle_id`` is then the scenario's id); ``agent`` is the dict of
    :meth:`umbra.Engine.phantoms` it came from.
    """

    obstacle_id: int
    obstacle_type: ObstacleType
    prediction: SetBasedPrediction
    obstacle_role: ObstacleRole = ObstacleRole.PHANTOM
    phantom: bool = True
    agent: Dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def occupancy_set(self) -> List[Occupancy]:
        """The prediction's occupancies, one per time step."""
        return self.prediction.occupancy_set

    def occupancy_at_time(self, time_step: int) -> Optional[Occupancy]:
        """The occupancy at a time step, or None outside the prediction."""
        return self.prediction.occupancy_at_time_step(time_step)


def _name(value: Any) -> str:
    """An enum's ``.value`` (or the string itself)."""
    return str(getattr(value, "value", value))


def _lanelets_of(network: Any) -> List[Any]:
    if hasattr(network, "lanelet_network"):  # a Scenario
        network = network.lanelet_network
    if hasattr(network, "lanelets"):  # a LaneletNetwork
        network = network.lanelets
    return list(network)


def _lanelet_types(lanelet: Any) -> List[str]:
    raw = getattr(lanelet, "lanelet_type", None)
    if raw is None:
        return ["urban"]
    if isinstance(raw, str) or hasattr(raw, "value"):
        raw = [raw]
    names = sorted({_LANELET_TYPES_LOWER.get(_name(t).lower(), "unknown") for t in raw})
    return names or ["urban"]


def lanelet_dicts(lanelet_network: Any) -> List[Dict[str, Any]]:
    """The lanelets as the dicts :meth:`umbra.RoadNetwork.from_lanelets` takes.

    ``lanelet_network``: a commonroad-io ``LaneletNetwork``, a ``Scenario``
    (its ``lanelet_network``) or an iterable of ``Lanelet``.
    """
    out = []
    for ll in _lanelets_of(lanelet_network):
        d = {
            "id": int(ll.lanelet_id),
            "left": np.asarray(ll.left_vertices, dtype=float),
            "right": np.asarray(ll.right_vertices, dtype=float),
            "successors": [int(i) for i in (getattr(ll, "successor", None) or [])],
            "predecessors": [int(i) for i in (getattr(ll, "predecessor", None) or [])],
            "type": _lanelet_types(ll),
        }
        for side in ("adj_left", "adj_right"):
            ref = getattr(ll, side, None)
            if ref is not None:
                same = getattr(ll, side + "_same_direction", None)
                d[side] = int(ref)
                d[side + "_same_direction"] = True if same is None else bool(same)
        out.append(d)
    return out


def network_from_commonroad(lanelet_network: Any) -> _umbra.RoadNetwork:
    """An :class:`umbra.RoadNetwork` from a commonroad-io ``LaneletNetwork`` (or ``Scenario``, or lanelets).

    Raises :class:`umbra.InputError` for what ``from_lanelets`` rejects
    (duplicate ids, links to unknown lanelets, degenerate bounds).
    """
    return _umbra.RoadNetwork.from_lanelets(lanelet_dicts(lanelet_network))


def _time_step(state: Any) -> Optional[int]:
    """A state's time step: an int, or an Interval's start."""
    t = getattr(state, "time_step", None)
    if t is None:
        return None
    if hasattr(t, "start"):
        return int(t.start)
    return int(t)


def _obstacles_of(scenario: Any) -> List[Tuple[Any, str]]:
    """(obstacle, role) for every dynamic, static and environment obstacle, by obstacle id."""
    out = []
    for attr, role in (("dynamic_obstacles", "dynamic"), ("static_obstacles", "static"),
                       ("environment_obstacle", "environment")):
        out += [(o, role) for o in (getattr(scenario, attr, None) or [])]
    return sorted(out, key=lambda od: int(od[0].obstacle_id))


def obstacle_slots(scenario: Any) -> Dict[int, int]:
    """Obstacle id -> slot (0, 1, ...; by id): an obstacle's identity in :meth:`umbra.Engine.step`.

    ``len(obstacle_slots(scenario))`` is the ``max_obstacles`` an Engine needs.
    """
    return {int(o.obstacle_id): k for k, (o, _) in enumerate(_obstacles_of(scenario))}


# An environment obstacle (a building) has no state: its shape is in world
# coordinates, as if at the origin, at every time step (the reader's rule).
_ORIGIN = type("_Origin", (), {"position": (0.0, 0.0), "orientation": 0.0, "velocity": 0.0})()


def _state_at(obstacle: Any, time_step: int, role: str) -> Any:
    """The obstacle's state at a time step, or None: static ones from their initial
    time step on, dynamic ones at their initial state's and trajectory's time steps."""
    init = getattr(obstacle, "initial_state", None)
    if role == "environment" and init is None:
        return _ORIGIN
    t0 = _time_step(init)
    if role != "dynamic":
        return init if t0 is None or time_step >= t0 else None
    if t0 is None or t0 == time_step:
        return init
    trajectory = getattr(getattr(obstacle, "prediction", None), "trajectory", None)
    states = getattr(trajectory, "state_list", None) or []
    if states:
        first = _time_step(states[0])
        k = time_step - first if first is not None else -1
        if 0 <= k < len(states) and _time_step(states[k]) == time_step:
            return states[k]
    return next((s for s in states if _time_step(s) == time_step), None)


def _pose(state: Any) -> Tuple[float, float, float, float]:
    """(x, y, orientation, speed); a point-mass state's velocity_y gives heading and speed."""
    x, y = (float(v) for v in np.asarray(state.position, dtype=float)[:2])
    vx = float(getattr(state, "velocity", 0.0) or 0.0)
    vy = getattr(state, "velocity_y", None)
    orientation = getattr(state, "orientation", None)
    if vy is not None:
        speed = math.hypot(vx, float(vy))
        if orientation is None:
            orientation = math.atan2(float(vy), vx) if speed > 0 else 0.0
    else:
        speed = vx
    return x, y, float(orientation or 0.0), speed


def _box(shape: Any, x: float, y: float, heading: float) -> Optional[Tuple[float, float, float, float, float]]:
    """(centre x, centre y, heading, length, width) of a shape at a pose (umbra's obstacle_box rule)."""
    if hasattr(shape, "shapes"):  # ShapeGroup: the first primitive decides
        return _box(shape.shapes[0], x, y, heading) if shape.shapes else None
    center = np.asarray(getattr(shape, "center", (0.0, 0.0)), dtype=float)
    if hasattr(shape, "length") and hasattr(shape, "width"):  # Rectangle
        length, width = float(shape.length), float(shape.width)
        box_heading = heading + float(getattr(shape, "orientation", 0.0) or 0.0)
    elif hasattr(shape, "radius"):  # Circle
        length = width = 2.0 * float(shape.radius)
        box_heading = heading
    elif hasattr(shape, "vertices"):  # Polygon: bounding box in the obstacle's frame
        v = np.asarray(shape.vertices, dtype=float)
        if v.size == 0:
            return None
        lo, hi = v.min(axis=0), v.max(axis=0)
        center = 0.5 * (lo + hi)
        length, width = float(hi[0] - lo[0]), float(hi[1] - lo[1])
        box_heading = heading
    else:
        return None
    c, s = math.cos(heading), math.sin(heading)
    cx = x + c * center[0] - s * center[1]
    cy = y + s * center[0] + c * center[1]
    return cx, cy, box_heading, length, width


def obstacles_from_commonroad(scenario: Any, time_step: int,
                              slots: Optional[Dict[int, int]] = None) -> List[Dict[str, Any]]:
    """The scenario's obstacles present at ``time_step`` as the dicts :meth:`umbra.Engine.step` takes.

    Each dict: slot (``slots[obstacle_id]``, default :func:`obstacle_slots`),
    id, type (umbra's: pedestrian, bicycle, truck, bus, motorcycle, else
    car), static (a static obstacle), building, x, y, heading, length, width
    (the box of the shape at the state), velocity. Dynamic obstacles are
    present from their initial state's time step through their trajectory's
    last state; static ones from their initial state's time step on;
    environment obstacles (``environment_obstacle``: buildings, shapes in
    world coordinates) always. Obstacles without a state at the step or with
    an empty shape are left out.
    """
    slots = obstacle_slots(scenario) if slots is None else slots
    out = []
    for obstacle, role in _obstacles_of(scenario):
        state = _state_at(obstacle, time_step, role)
        if state is None or getattr(state, "position", None) is None:
            continue
        x, y, heading, speed = _pose(state)
        box = _box(obstacle.obstacle_shape, x, y, heading)
        if box is None:
            continue
        kind = _name(getattr(obstacle, "obstacle_type", "car"))
        oid = int(obstacle.obstacle_id)
        out.append({
            "slot": slots[oid], "id": oid, "type": kind if kind in _AGENT_TYPES else "car",
            "static": role != "dynamic", "building": kind == "building",
            "x": box[0], "y": box[1], "heading": box[2], "length": box[3], "width": box[4], "velocity": speed,
        })
    return out


def ego_from_state(state: Any) -> List[float]:
    """A state (position, orientation, velocity; e.g. a planning problem's initial state) as
    the ego ``[x, y, orientation, velocity]`` of :meth:`umbra.Engine.step`."""
    return list(_pose(state))


def _agents(engine: _umbra.Engine, include_tracked: bool) -> List[Dict[str, Any]]:
    return [a for a in engine.phantoms() if include_tracked or a["phantom"]]


def _start_step(engine: _umbra.Engine, time_step: Optional[int]) -> int:
    if time_step is not None:
        return int(time_step)
    if engine.last_step is None:
        raise ValueError("the engine has not stepped yet")
    return int(engine.last_step)


def _classes(as_commonroad: bool) -> Dict[str, Any]:
    if not as_commonroad:
        return dict(Rectangle=Rectangle, ShapeGroup=ShapeGroup, Occupancy=Occupancy,
                    SetBasedPrediction=SetBasedPrediction)
    # commonroad-io is optional (and has no type information): not checked.
    from commonroad.geometry.shape import Rectangle as CrRectangle, ShapeGroup as CrShapeGroup  # type: ignore
    from commonroad.prediction.prediction import (  # type: ignore
        Occupancy as CrOccupancy, SetBasedPrediction as CrPrediction)
    return dict(Rectangle=CrRectangle, ShapeGroup=CrShapeGroup, Occupancy=CrOccupancy,
                SetBasedPrediction=CrPrediction)


def _occupancies(agent: Dict[str, Any], t0: int, sigmas: float, cls: Dict[str, Any]) -> List[Any]:
    """One occupancy per prediction row: a rectangle per prediction (a ShapeGroup of several)."""
    pred, cov = agent["predictions"], agent.get("covariances")
    out = []
    for k in range(pred.shape[1]):
        rects = []
        for j in range(pred.shape[0]):
            grow = 0.0
            if sigmas > 0 and cov is not None:
                grow = 2.0 * sigmas * math.sqrt(max(float(np.linalg.eigvalsh(cov[j, k]).max()), 0.0))
            rects.append(cls["Rectangle"](agent["length"] + grow, agent["width"] + grow,
                                          np.array(pred[j, k, :2], dtype=float), float(pred[j, k, 2])))
        shape = rects[0] if len(rects) == 1 else cls["ShapeGroup"](rects)
        out.append(cls["Occupancy"](t0 + k, shape))
    return out


def phantom_obstacles(engine: _umbra.Engine, time_step: Optional[int] = None, include_tracked: bool = True,
                      first_id: Optional[int] = None, sigmas: float = 0.0,
                      as_commonroad: bool = False) -> List[Any]:
    """The engine's hidden agents of its last step as ``PhantomObstacle``-shaped objects.

    time_step: the time index of occupancy row 0 (default: ``engine.last_step``);
    row k is at ``time_step + k`` (steps of the engine's dt). include_tracked:
    also obstacles tracked out of sight (``phantom`` False, the scenario's
    obstacle id). first_id: ids ``first_id, first_id + 1, ...`` in order
    (unique within one call; default: the engine's ids, stable across steps:
    phantoms have the top bit of 64 set, tracked obstacles their own id).
    sigmas: grow each rectangle's length and width by 2 x sigmas x the
    standard deviation of the position (largest eigenvalue); 0: the body.
    as_commonroad: build commonroad-io's own PhantomObstacle,
    SetBasedPrediction, Occupancy, Rectangle and ShapeGroup (needs
    commonroad-io; their obstacle_type stays commonroad-io's default, and
    umbra's ``phantom`` and ``agent`` are not set).
    """
    t0 = _start_step(engine, time_step)
    cls = _classes(as_commonroad)
    out = []
    for n, agent in enumerate(_agents(engine, include_tracked)):
        oid = agent["id"] if first_id is None else first_id + n
        prediction = cls["SetBasedPrediction"](t0, _occupancies(agent, t0, sigmas, cls))
        if as_commonroad:
            from commonroad.scenario.obstacle import PhantomObstacle as CrPhantomObstacle  # type: ignore
            obstacle = CrPhantomObstacle(oid, prediction)
        else:
            kind = ObstacleType(agent["type"])
            obstacle = PhantomObstacle(oid, kind, prediction, phantom=bool(agent["phantom"]), agent=agent)
        out.append(obstacle)
    return out


def prediction_dicts(engine: _umbra.Engine, include_tracked: bool = True, all_predictions: bool = False,
                     from_step: int = 1) -> Dict[Union[int, Tuple[int, int]], Dict[str, Any]]:
    """The engine's hidden agents' predictions as Frenetix-style dicts.

    ``{agent_id: {'pos_list': N x 2, 'cov_list': N x 2 x 2, 'orientation_list': N,
    'v_list': N, 'shape': {'length': l, 'width': w}, 'type': str, 'phantom': bool}}``
    with rows ``from_step`` .. T-1 of the engine's predictions (row k is k x dt
    after the step; Frenetix's lists start one step ahead, hence the default
    1; 0 includes the current pose). An agent has several predictions (paths
    x end speeds): by default the first; all_predictions: every one, keyed
    ``(agent_id, j)``. include_tracked: also obstacles tracked out of sight.
    """
    out: Dict[Union[int, Tuple[int, int]], Dict[str, Any]] = {}
    for agent in _agents(engine, include_tracked):
        pred, cov = agent["predictions"], agent["covariances"]
        for j in range(pred.shape[0] if all_predictions else min(1, pred.shape[0])):
            key = (agent["id"], j) if all_predictions else agent["id"]
            out[key] = {
                "pos_list": np.ascontiguousarray(pred[j, from_step:, :2]),
                "cov_list": np.ascontiguousarray(cov[j, from_step:]),
                "orientation_list": np.ascontiguousarray(pred[j, from_step:, 2]),
                "v_list": np.ascontiguousarray(pred[j, from_step:, 3]),
                "shape": {"length": float(agent["length"]), "width": float(agent["width"])},
                "type": agent["type"],
                "phantom": bool(agent["phantom"]),
            }
    return out

