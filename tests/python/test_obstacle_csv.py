"""Scenario.with_obstacles: an object-list CSV adds obstacles that
obstacles_at() hands to Engine.step, on a Lanelet2 map without obstacles
and on the bundled scenario; bad files raise InputError with the line."""
import os

import pytest

import umbra

SRC = os.path.join(os.path.dirname(__file__), "..", "..")
BUNDLED = os.path.join(SRC, "samples", "scenarios", "umbra_t_junction.xml")
AUTOWARE = os.path.join(os.environ.get("UMBRA_SHARED_DIR", ""), "maps", "lanelet2", "autoware_test_map.osm")
HEADER = "step,id,type,x,y,orientation,length,width,velocity\n"


def write(tmp_path, text):
    p = tmp_path / "list.csv"
    p.write_text(HEADER + text)
    return str(p)


def test_adds_dynamic_and_static_obstacles(tmp_path):
    sc = umbra.read_commonroad(BUNDLED)
    csv = write(tmp_path, "0,900001,car,-53,-1.75,0,4.5,1.8,1\n2,900001,car,-52.8,-1.75,0,4.5,1.8,1\n"
                          "0,900002,pedestrian,-50,4,0,0.6,0.6,0\n")
    more = sc.with_obstacles(csv)
    assert more.obstacle_count == sc.obstacle_count + 2
    assert sc.obstacle_count == more.obstacle_count - 2  # the original is unchanged
    # Step 1 is interpolated between the car's rows (with a warning); the
    # pedestrian (one row) stands for the whole scenario.
    at1 = {o["id"]: o for o in more.obstacles_at(1)}
    assert at1[900001]["x"] == pytest.approx(-52.9)
    assert 900002 in {o["id"] for o in more.obstacles_at(more.last_step())}
    assert any("skips 1 time steps" in w for w in more.warnings)


def test_errors_name_the_line(tmp_path):
    sc = umbra.read_commonroad(BUNDLED)
    with pytest.raises(umbra.InputError, match=r"list\.csv:2: 'x' value 'east' is not a number"):
        sc.with_obstacles(write(tmp_path, "0,1,car,east,0,0,4,2,0\n"))


@pytest.mark.skipif(not os.path.exists(AUTOWARE), reason="shared Lanelet2 maps not found")
def test_on_a_lanelet2_map_the_engine_sees_them(tmp_path):
    sc, _ = umbra.read_lanelet2(AUTOWARE)
    assert sc.obstacle_count == 0
    # A car 8 m ahead of an ego on the map (the autoware map's local frame).
    more = sc.with_obstacles(write(tmp_path, "0,1,car,3766.0,73746.4,0.48,4.5,1.8,0\n"))
    net = umbra.RoadNetwork(more)
    eng = umbra.Engine(net, max_obstacles=max(1, more.obstacle_count))
    res = eng.step((3758.78, 73742.62, 0.48, 5.0), more.obstacles_at(0), step=0)
    assert res["visible_obstacles"] == 1
