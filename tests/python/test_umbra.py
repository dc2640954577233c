"""Tests of the umbra Python module (python/: umbra_module.cpp, bind_*.cpp).

Run by ctest (python_tests) with PYTHONPATH set to the module's build
directory and UMBRA_SOURCE_DIR / UMBRA_BINARY / UMBRA_SHARED_DIR set.
"""
import glob
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import umbra

SRC = os.environ.get("UMBRA_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
TJ = os.path.join(SRC, "samples", "scenarios", "umbra_t_junction.xml")


def straight(lid, x0, x1, hw, successors=()):
    return {"id": lid, "left": [[x0, hw], [x1, hw]], "right": [[x0, -hw], [x1, -hw]],
            "successors": list(successors)}


def ego_along(route, s, v):
    x, y, h = route.pose(s)
    return [x, y, h, v]


def tjunction_engine(config=None):
    sc = umbra.read_commonroad(TJ)
    net = umbra.RoadNetwork(sc)
    route = umbra.plan_route(net, sc)
    eng = umbra.Engine(net, config, dt=sc.dt, max_obstacles=sc.obstacle_count)
    eng.set_reference(route)
    return sc, net, route, eng


def test_read_scenario_and_network():
    sc = umbra.read_commonroad(TJ)
    assert sc.dt == pytest.approx(0.1)
    assert sc.lanelet_count > 0 and sc.obstacle_count > 0
    net = umbra.RoadNetwork(sc)
    assert net.size == sc.lanelet_count
    poly = net.lane_polygon(0)
    assert poly.ndim == 2 and poly.shape[1] == 2 and poly.shape[0] >= 4
    route = umbra.plan_route(net, sc)
    assert route.length > 10 and len(route.lanes) >= 1


def test_input_error_has_the_programs_message():
    # Unusable files raise umbra.InputError with the message `umbra validate`
    # prints after "error: " ("FILE:LINE: what").
    bad = sorted(glob.glob(os.path.join(SRC, "tests", "data", "bad", "*.xml")))
    binary = os.environ.get("UMBRA_BINARY")
    raised = compared = 0
    for path in bad:
        try:
            umbra.RoadNetwork(umbra.read_commonroad(path))
            continue  # unusable only later (e.g. its planning problem)
        except umbra.InputError as e:
            msg = str(e)
        raised += 1
        assert msg.startswith(path + ":"), msg
        if binary:
            p = subprocess.run([binary, "validate", path], capture_output=True, text=True)
            assert p.returncode == 2, path
            assert "error: " + msg in p.stderr.splitlines(), (msg, p.stderr)
            compared += 1
    assert raised >= 5
    assert not binary or compared == raised
    assert issubclass(umbra.InputError, ValueError)
    with pytest.raises(umbra.InputError, match="/no/such/file.xml"):
        umbra.read_commonroad("/no/such/file.xml")


def test_network_from_lanelets_closed_form_visible_area():
    net = umbra.RoadNetwork.from_lanelets([straight(1, -20, 0, 2, [2]), straight(2, 0, 20, 2)])
    eng = umbra.Engine(net, dt=0.1, max_obstacles=4)
    r = eng.step([0.0, 0.0, 0.0, 0.0])
    assert r["visible_area_m2"] == pytest.approx(160.0, abs=0.5)
    cells = eng.visible_cells()
    assert set(cells) == {"x", "y", "area", "weight", "lane"}
    assert cells["weight"].sum() == pytest.approx(r["visible_area_m2"], rel=1e-4)
    assert cells["x"].min() > -20 and cells["x"].max() < 20
    assert np.all(np.abs(cells["y"]) < 2)
    assert set(np.unique(cells["lane"])) == {0, 1}
    with pytest.raises(umbra.InputError, match="lanelets: lanelet 1: successor 7 is not a lanelet"):
        umbra.RoadNetwork.from_lanelets([straight(1, 0, 10, 2, [7])])


def test_box_occludes_array_and_dicts_agree():
    net = umbra.RoadNetwork.from_lanelets([straight(1, -10, 90, 2)])
    ego = [0.0, 0.0, 0.0, 5.0]
    boxes = np.array([[10, 0, 0, 2, 4.2], [30, 0, 0, 4.5, 1.8]], dtype=float)
    a = umbra.Engine(net, max_obstacles=4)
    ra = a.step(ego, boxes)
    b = umbra.Engine(net, max_obstacles=4)
    rb = b.step(ego, [dict(x=r[0], y=r[1], heading=r[2], length=r[3], width=r[4]) for r in boxes])
    c = umbra.Engine(net, max_obstacles=4)
    rc = c.step(ego, boxes.tolist())  # a list of rows, as the README shows
    for k in ("visible_area_m2", "occluded_area_all_m2", "visible_obstacles"):
        assert ra[k] == rb[k] == rc[k]
    assert ra["visible_obstacles"] == 1
    assert ra["sensor_inside"] == -1
    # An ego inside the first box: that box occludes nothing and is reported.
    d = umbra.Engine(net, max_obstacles=4)
    rd = d.step([10.0, 0.0, 0.0, 0.0], boxes)
    assert rd["sensor_inside"] == 0
    assert [o["visible"] for o in a.observations()] == [True, False]
    vis, occ = a.visible_cells(), a.occluded_cells()
    assert vis["x"].max() < 10 and occ["x"].min() > 9
    assert ra["visible_area_m2"] == pytest.approx(76.0, abs=1.5)
    # Visible and occluded cells are disjoint.
    v = set(zip(vis["x"].round(3), vis["y"].round(3)))
    assert not v & set(zip(occ["x"].round(3), occ["y"].round(3)))


def test_bad_inputs_raise():
    net = umbra.RoadNetwork.from_lanelets([straight(1, 0, 50, 2)])
    eng = umbra.Engine(net, max_obstacles=1)
    with pytest.raises(ValueError, match="more than max_obstacles"):
        eng.step([5, 0, 0, 0], np.zeros((2, 5)))
    with pytest.raises(ValueError, match="N x 5"):
        eng.step([5, 0, 0, 0], np.zeros((1, 3)))
    with pytest.raises(umbra.InputError, match="not finite"):
        eng.step([math.nan, 0, 0, 0])
    with pytest.raises(ValueError, match="N x T x 4"):
        eng.assess(np.zeros((2, 5)))
    cfg = umbra.EngineConfig()
    cfg.resolution_m = -1
    with pytest.raises(umbra.InputError, match="resolution"):
        umbra.Engine(net, cfg)


def test_tjunction_phantoms_predictions_and_assess():
    sc, net, route, eng = tjunction_engine()
    x, y, _, v = sc.initial_state()
    s0 = route.project(x, y)[0]
    seen_phantoms = 0
    for t in range(30):
        r = eng.step(ego_along(route, s0 + v * sc.dt * t, v), sc.obstacles_at(t), step=t)
        assert r["occluded_area_m2"] <= r["memoryless_occluded_area_m2"] + 1e-6
        seen_phantoms = max(seen_phantoms, r["phantoms"])
    assert seen_phantoms > 0
    agents = eng.phantoms()
    assert agents, "the parked truck hides a phantom at step 29"
    T = eng.horizon_steps
    for a in agents:
        p = a["predictions"]
        assert p.shape[1:] == (T, 5) and p.shape[0] >= 1
        # A prediction starts at the agent.
        assert p[0, 0, 0] == pytest.approx(a["x"], abs=1e-6) and p[0, 0, 1] == pytest.approx(a["y"], abs=1e-6)
    # Driving exactly along a phantom's first prediction is risky; 1 km away is not.
    p = agents[0]["predictions"][0]
    traj = np.zeros((2, T, 4))
    traj[0] = p[:, :4]
    traj[1] = p[:, :4]
    traj[1, :, 0] += 1000.0
    res = eng.assess(traj)
    assert res["max_probability"][0] > 0.5 and res["max_risk"][0] > 0
    assert res["max_probability"][1] == 0 and res["max_risk"][1] == 0 and res["worst_agent"][1] == -1
    assert res["passes"].dtype == bool and res["selected"] in (0, 1)


def test_sample_script_writes_pngs(tmp_path):
    script = os.path.join(SRC, "samples", "python", "t_junction.py")
    p = subprocess.run([sys.executable, script, "--steps", "15", "--out", str(tmp_path)], capture_output=True,
                       text=True, env=dict(os.environ, MPLBACKEND="Agg"))
    assert p.returncode == 0, p.stderr
    for name in ("occluded_area.png", "phantoms.png"):
        f = tmp_path / name
        assert f.exists() and f.stat().st_size > 10_000


def test_profiles_from_python():
    paper = umbra.EngineConfig.from_profile("paper")
    strict = umbra.EngineConfig.from_profile("strict")
    assert paper.profile == "paper" and strict.profile == "strict"
    assert paper.safety.harm_parties == "phantom" and strict.safety.harm_parties == "both"
    assert paper.safety.vehicle_fit == "partial" and strict.safety.vehicle_fit == "whole"
    assert umbra.EngineConfig().to_yaml() == paper.to_yaml()
    c = umbra.EngineConfig.from_yaml_string("r_max: 0.2\n", profile="strict")
    assert c.safety.fallback == "collision_free" and abs(c.safety.r_max - 0.2) < 1e-12
    c.cadence_steps = 3
    assert "cadence_steps: 3 " in c.to_yaml()
    # An option outside both profiles, set from Python and kept in the YAML.
    assert not paper.safety.drop_tracks_in_view and not strict.safety.drop_tracks_in_view
    c.safety.drop_tracks_in_view = True
    assert "drop_tracks_in_view: true " in c.to_yaml()
    assert umbra.EngineConfig.from_yaml_string(c.to_yaml()).safety.drop_tracks_in_view
    with pytest.raises(Exception):
        umbra.EngineConfig.from_profile("lenient")


def test_several_sensors_from_python():
    cfg = umbra.EngineConfig()
    assert cfg.sensors == []
    cfg.tracking = False
    # Two 60 deg wedges of 30 m, forward and backward, on a 40 m wide road.
    cfg.sensors = [umbra.SensorMount(range_m=30, fov_deg=60), umbra.SensorMount(yaw_rad=math.pi, range_m=30, fov_deg=60)]
    assert len(cfg.sensors) == 2 and cfg.sensors[1].yaw_rad == math.pi
    assert "sensors: [{x_m: 0, y_m: 0, yaw_rad: 0, range_m: 30, fov_deg: 60}, " in cfg.to_yaml()
    back = umbra.EngineConfig.from_yaml_string(cfg.to_yaml())
    assert [(s.yaw_rad, s.range_m, s.fov_deg) for s in back.sensors] == [(0, 30, 60), (math.pi, 30, 60)]
    net = umbra.RoadNetwork.from_lanelets([straight(1, -40, 40, 20)])
    r = umbra.Engine(net, cfg).step([0, 0, 0, 0])
    sectors = 2 * (60 / 360) * math.pi * 30 ** 2
    assert r["visible_area_m2"] == pytest.approx(sectors, rel=0.01)
    cfg.sensors = [umbra.SensorMount(range_m=0)]
    with pytest.raises(umbra.InputError, match="range_m"):
        umbra.Engine(net, cfg)
    with pytest.raises(umbra.InputError, match=r"<string>:2: a sensor's fov_deg"):
        umbra.EngineConfig.from_yaml_string("sensors:\n  - {fov_deg: 400}\n")
