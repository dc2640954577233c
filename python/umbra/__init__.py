"""umbra: occlusion-aware visibility, occlusion tracking, phantoms and risk.

The compiled core is the extension ``umbra._umbra`` (pybind11); this package
re-exports every name of it, so ``umbra.Engine`` is ``umbra._umbra.Engine``.
``umbra.commonroad_io`` converts commonroad-io objects (duck-typed: umbra
does not depend on commonroad-io) into what the engine takes, and its
phantoms back into PhantomObstacle-shaped objects and Frenetix-style
prediction dicts.

    import umbra
    sc = umbra.read_commonroad("samples/scenarios/umbra_t_junction.xml")
    net = umbra.RoadNetwork(sc)
    eng = umbra.Engine(net, dt=sc.dt, max_obstacles=sc.obstacle_count)
    eng.set_reference(umbra.plan_route(net, sc))
    r = eng.step([-45, -1.75, 0, 7], sc.obstacles_at(0), step=0)

``umbra.sweep`` runs ``umbra evaluate``'s jobs (``umbra.evaluate_scenario``)
on dask.distributed: ``python3 -m umbra.sweep DIR... [--scheduler ADDR]``.

Documentation: docs/python.md (install, the adapter, stubs) and docs/api.md.
"""
from ._umbra import (
    Engine,
    EngineConfig,
    InputError,
    Replay,
    RoadNetwork,
    Route,
    SafetyConfig,
    Scenario,
    SensorMount,
    __version__,
    evaluate_scenario,
    evaluation_csv_header,
    retain_freed_memory,
    evaluation_csv_row,
    evaluation_files,
    occupancy_grid_file_segments,
    occupancy_grid_segments,
    plan_route,
    point_cloud_file_segments,
    point_cloud_segments,
    read_commonroad,
    read_lanelet2,
    read_occupancy_grid,
    read_point_cloud,
)

__all__ = [
    "Engine",
    "EngineConfig",
    "InputError",
    "Replay",
    "RoadNetwork",
    "Route",
    "SafetyConfig",
    "Scenario",
    "SensorMount",
    "evaluate_scenario",
    "evaluation_csv_header",
    "retain_freed_memory",
    "evaluation_csv_row",
    "evaluation_files",
    "occupancy_grid_file_segments",
    "occupancy_grid_segments",
    "plan_route",
    "point_cloud_file_segments",
    "point_cloud_segments",
    "read_commonroad",
    "read_lanelet2",
    "read_occupancy_grid",
    "read_point_cloud",
]
