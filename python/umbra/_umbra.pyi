"""Type stubs of umbra's compiled core, the extension ``umbra._umbra`` (python/bind_*.cpp).

Dicts are plain ``dict``s (their keys: the docstrings and docs/python.md);
arrays are NumPy ``float64`` unless said otherwise.
"""
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

_Points = Union[npt.ArrayLike, Sequence[Sequence[float]]]
_Obstacles = Union[npt.ArrayLike, Sequence[Sequence[float]], Sequence[Dict[str, Any]], None]

class InputError(ValueError):
    """Unusable input; the message is 'FILE:LINE: what'."""

class Scenario:
    """A CommonRoad scenario as read by read_commonroad()."""

    @property
    def file(self) -> str: ...
    @property
    def version(self) -> str: ...
    @property
    def benchmark_id(self) -> str: ...
    @property
    def dt(self) -> float: ...
    @property
    def warnings(self) -> List[str]: ...
    @property
    def lanelet_count(self) -> int: ...
    @property
    def obstacle_count(self) -> int: ...
    @property
    def planning_problem_count(self) -> int: ...
    def last_step(self) -> int: ...
    def initial_state(self) -> Tuple[float, float, float, float]: ...
    def obstacles_at(self, step: int) -> List[Dict[str, Any]]: ...

def read_commonroad(path: str) -> Scenario: ...
def read_lanelet2(
    path: str, origin: Optional[Tuple[float, float]] = None, projection: str = "auto"
) -> Tuple[Scenario, List[Tuple[Tuple[float, float], Tuple[float, float]]]]: ...

class RoadNetwork:
    """The road network: lanes (indices 0 .. size-1) linked by successors and neighbours."""

    def __init__(self, scenario: Scenario) -> None: ...
    @staticmethod
    def from_lanelets(lanelets: List[Dict[str, Any]]) -> "RoadNetwork": ...
    @property
    def size(self) -> int: ...
    @property
    def warnings(self) -> List[str]: ...
    def lane_ids(self) -> List[int]: ...
    def index_of(self, lanelet_id: int) -> Optional[int]: ...
    def lane_links(self, index: int) -> Dict[str, Any]: ...
    def lane_polygon(self, index: int) -> npt.NDArray[np.float64]: ...

class Route:
    """A planned route: lane indices and the smooth reference path."""

    @property
    def lanes(self) -> List[int]: ...
    @property
    def reaches_goal(self) -> bool: ...
    @property
    def length(self) -> float: ...
    @property
    def points(self) -> npt.NDArray[np.float64]: ...
    def pose(self, s: float) -> Tuple[float, float, float]: ...
    def project(self, x: float, y: float) -> Optional[Tuple[float, float]]: ...

@overload
def plan_route(network: RoadNetwork, scenario: Scenario) -> Route: ...
@overload
def plan_route(network: RoadNetwork, start: Sequence[float], goal: Optional[Sequence[float]] = None,
               goal_lanelets: Sequence[int] = ...) -> Route: ...

class SafetyConfig:
    """Safety parameters (EngineConfig.safety)."""

    max_pedestrians: int
    max_vehicles: int
    max_tracked: int
    max_predictions_per_agent: int
    max_trajectories: int
    horizon_s: float
    r_max: float
    harm_max: float
    spawn_cars: bool
    spawn_bicycles: bool
    spawn_trucks: bool
    min_occluded_area_m2: float
    harm_parties: str
    vehicle_fit: str
    vehicle_order: str
    phantoms_on_route: bool
    pedestrians_on_walkable: bool
    pedestrians_behind_buildings: bool
    pedestrians_behind_turns: bool
    fallback: str

class SensorMount:
    """One sensor on the ego: mount offset (x forward, y left), yaw, range, field of view."""

    x_m: float
    y_m: float
    yaw_rad: float
    range_m: float
    fov_deg: float
    def __init__(
        self, x_m: float = 0.0, y_m: float = 0.0, yaw_rad: float = 0.0, range_m: float = 60.0, fov_deg: float = 360.0
    ) -> None: ...

class EngineConfig:
    """Engine parameters; from_yaml/to_yaml hold every one."""

    resolution_m: float
    sensor_range_m: float
    sensor_fov_deg: float
    sensors: List[SensorMount]
    bicycles_occlude: bool
    tracking: bool
    update_every: int
    max_cells: int
    max_columns: int
    threads: int
    profile: str
    cadence_steps: int
    tracking_model: str
    inflow: bool
    reinit: str
    min_area_m2: float
    safety: SafetyConfig
    def __init__(self) -> None: ...
    @staticmethod
    def from_yaml(path: str, profile: str = "paper") -> "EngineConfig": ...
    @staticmethod
    def from_yaml_string(yaml: str, profile: str = "paper") -> "EngineConfig": ...
    @staticmethod
    def from_profile(name: str) -> "EngineConfig": ...
    def to_yaml(self) -> str: ...

class Engine:
    """The grid engine and the safety assessment, stepped with obstacle boxes."""

    def __init__(self, network: RoadNetwork, config: Optional[EngineConfig] = None, dt: float = 0.1,
                 max_obstacles: int = 64) -> None: ...
    @overload
    def set_reference(self, route: Route) -> None: ...
    @overload
    def set_reference(self, points: _Points, lanes: List[int] = ...) -> None: ...
    def step(self, ego: Sequence[float], obstacles: _Obstacles = None, step: Optional[int] = None) -> Dict[str, Any]: ...
    def visible_cells(self) -> Dict[str, npt.NDArray[Any]]: ...
    def occluded_cells(self) -> Dict[str, npt.NDArray[Any]]: ...
    def observations(self) -> List[Dict[str, Any]]: ...
    def phantoms(self) -> List[Dict[str, Any]]: ...
    @property
    def horizon_steps(self) -> int: ...
    @property
    def cell_count(self) -> int: ...
    @property
    def road_area_m2(self) -> float: ...
    @property
    def dt(self) -> float: ...
    @property
    def max_obstacles(self) -> int: ...
    @property
    def last_step(self) -> Optional[int]: ...
    def assess(self, trajectories: npt.ArrayLike) -> Dict[str, Any]: ...

class Replay:
    """A scenario replayed through the grid engine with its own obstacles (as `umbra run`)."""

    def __init__(self, scenario: Scenario, network: RoadNetwork, config: Optional[EngineConfig] = None,
                 safety: bool = True) -> None: ...
    def step(self, t: int, ego: Sequence[float]) -> Dict[str, Any]: ...
    def observations(self) -> List[Dict[str, Any]]: ...
