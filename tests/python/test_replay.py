"""umbra.Replay against the program: `umbra run` replays the bundled
T-junction through the same pipeline (umbra::Replay), so Replay.step with the
ego states of its steps.csv gives the same visible areas.

Needs UMBRA_BINARY (the umbra program); ctest's python_tests sets it.
"""
import csv
import gc
import os
import subprocess

import pytest

import umbra

SRC = os.environ.get("UMBRA_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
TJ = os.path.join(SRC, "samples", "scenarios", "umbra_t_junction.xml")
STEPS = 20


def program_steps(tmp_path):
    binary = os.environ.get("UMBRA_BINARY")
    if not binary or not os.path.exists(binary):
        pytest.skip("UMBRA_BINARY is not set to the umbra program")
    p = subprocess.run([binary, "run", TJ, "--steps", str(STEPS), "--out", str(tmp_path)], capture_output=True,
                       text=True)
    assert p.returncode == 0, p.stderr
    with open(tmp_path / "steps.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == STEPS
    return rows


def test_replay_matches_umbra_run(tmp_path):
    rows = program_steps(tmp_path)
    sc = umbra.read_commonroad(TJ)
    rep = umbra.Replay(sc, umbra.RoadNetwork(sc))
    phantoms = 0
    for row in rows:
        t = int(row["step"])
        ego = [float(row[k]) for k in ("ego_x", "ego_y", "ego_orientation", "ego_velocity")]
        r = rep.step(t, ego)
        assert r["step"] == t
        assert r["visible_area_m2"] == pytest.approx(float(row["visible_area_m2"]), abs=1e-3), t
        assert r["visible_obstacles"] == int(row["visible_obstacles"]), t
        # Tracking and the safety module (reference path: the route) run as in the program.
        assert r["occluded_area_m2"] == pytest.approx(float(row["occluded_area_m2"]), abs=1e-3), t
        assert (r["phantoms"], r["tracked"]) == (int(row["phantoms"]), int(row["tracked_obstacles"])), t
        phantoms = max(phantoms, r["phantoms"])
    assert [int(r["step"]) for r in rows] == list(range(STEPS))
    assert phantoms > 0
    obs = rep.observations()
    assert len(obs) == sc.obstacle_count
    assert sum(o["visible"] for o in obs) == int(rows[-1]["visible_obstacles"])


def test_replay_keeps_what_it_reads_alive():
    # The scenario and the network may go out of scope in Python.
    def make():
        sc = umbra.read_commonroad(TJ)
        return umbra.Replay(sc, umbra.RoadNetwork(sc), safety=False), sc.initial_state()

    rep, (x, y, h, v) = make()
    gc.collect()
    r = rep.step(0, [x, y, h, max(v, 1.0)])
    assert r["visible_area_m2"] > 0
    assert r["phantoms"] == 0 and r["tracked"] == 0  # safety off
    assert set(r) == {"step", "visible_area_m2", "occluded_area_m2", "occluded_area_all_m2",
                      "memoryless_occluded_area_m2", "visible_obstacles", "sensor_inside", "step_us", "phantoms",
                      "tracked"}


def test_replay_with_safety_places_phantoms():
    sc = umbra.read_commonroad(TJ)
    net = umbra.RoadNetwork(sc)
    route = umbra.plan_route(net, sc)
    x, y, _, v = sc.initial_state()
    s0 = route.project(x, y)[0]
    rep = umbra.Replay(sc, net)
    seen = 0
    for t in range(30):
        px, py, h = route.pose(s0 + v * sc.dt * t)
        seen = max(seen, rep.step(t, [px, py, h, v])["phantoms"])
    assert seen > 0, "the parked truck hides a phantom"
    with pytest.raises(umbra.InputError, match="not finite"):
        rep.step(30, [float("nan"), 0.0, 0.0, 0.0])


def test_replay_takes_a_config():
    sc = umbra.read_commonroad(TJ)
    net = umbra.RoadNetwork(sc)
    x, y, h, v = sc.initial_state()
    cfg = umbra.EngineConfig()
    cfg.sensor_range_m = 10.0
    near = umbra.Replay(sc, net, cfg, safety=False).step(0, [x, y, h, v])["visible_area_m2"]
    far = umbra.Replay(sc, net, safety=False).step(0, [x, y, h, v])["visible_area_m2"]
    assert 0 < near <= 3.1416 * 10.0 ** 2 < far
    cfg.resolution_m = -1
    with pytest.raises(umbra.InputError, match="resolution"):
        umbra.Replay(sc, net, cfg)
