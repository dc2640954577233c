"""Obstacle boxes with CommonRoad shape offsets through the Python module.

tests/data/shape_offsets.xml gives each obstacle a shape that is not centred
on its state; CommonRoad's rule: a primitive's centre and orientation are
relative to the state, so a box's centre is position + R(theta) * offset and a
rectangle's heading theta + its own orientation. The expected boxes are the
ones tests/test_obstacle_box.cpp checks the library against (same inputs,
same formula), so C++ and Python agree.
"""
import math
import os

import pytest

import umbra

SRC = os.environ.get("UMBRA_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
SHAPES = os.path.join(SRC, "tests", "data", "shape_offsets.xml")

EXACT = 1e-9


def offset_by(position, theta, offset):
    """position + R(theta) * offset."""
    c, s = math.cos(theta), math.sin(theta)
    return (position[0] + c * offset[0] - s * offset[1], position[1] + s * offset[0] + c * offset[1])


# At step 2 (every obstacle present): slot -> (centre, heading, length, width).
EXPECTED = {
    # rectangle 4.4 x 1.9, offset (1.2, -0.4), shape orientation 0.3, at (20, -1.75), theta 0.25
    0: (offset_by((20.0, -1.75), 0.25, (1.2, -0.4)), 0.25 + 0.3, 4.4, 1.9),
    # circle of radius 0.35, offset (0.5, 0.2), at (29.8, 2.2), theta 2.2: the square around it
    1: (offset_by((29.8, 2.2), 2.2, (0.5, 0.2)), 2.2, 0.7, 0.7),
    # polygon (1, 0) (3, 0.5) (2.5, 2) (0.5, 1.5): bounding box [0.5, 3] x [0, 2] in its frame,
    # offset (1.75, 1), 2.5 x 2; at (40.6, 0.95), theta -0.65
    2: (offset_by((40.6, 0.95), -0.65, (1.75, 1.0)), -0.65, 2.5, 2.0),
}


def check_box(o, slot):
    (cx, cy), heading, length, width = EXPECTED[slot]
    assert o["slot"] == slot
    assert o["x"] == pytest.approx(cx, abs=EXACT)
    assert o["y"] == pytest.approx(cy, abs=EXACT)
    assert math.remainder(o["heading"] - heading, 2 * math.pi) == pytest.approx(0.0, abs=EXACT)
    assert o["length"] == pytest.approx(length, abs=EXACT)
    assert o["width"] == pytest.approx(width, abs=EXACT)


def test_expected_values_are_the_documented_ones():
    # The numbers the C++ test's comments give, to their printed digits.
    assert EXPECTED[0][0] == pytest.approx((21.26166, -1.84068), abs=1e-5)
    assert EXPECTED[1][0] == pytest.approx((29.34405, 2.48655), abs=1e-5)
    assert EXPECTED[2][0] == pytest.approx((42.59833, 0.68701), abs=1e-5)


def test_obstacles_at_applies_shape_offsets():
    sc = umbra.read_commonroad(SHAPES)
    assert sc.warnings == []
    assert sc.obstacle_count == 3
    obs = sc.obstacles_at(2)
    assert [o["slot"] for o in obs] == [0, 1, 2]
    for o in obs:
        check_box(o, o["slot"])
    assert [o["id"] for o in obs] == [10, 11, 12]
    assert [o["type"] for o in obs] == ["car", "pedestrian", "car"]
    assert [o["static"] for o in obs] == [True, False, False]
    assert obs[1]["velocity"] == pytest.approx(1.3) and obs[2]["velocity"] == pytest.approx(2.5)
    assert not any(o["visible"] for o in obs)


def test_obstacles_without_a_pose_are_left_out():
    sc = umbra.read_commonroad(SHAPES)
    # The polygon's trajectory ends at step 2, the pedestrian's at 3; the parked vehicle stays.
    assert [o["slot"] for o in sc.obstacles_at(3)] == [0, 1]
    assert [o["slot"] for o in sc.obstacles_at(4)] == [0]
    check_box(sc.obstacles_at(4)[0], 0)


def test_replay_sees_the_same_boxes():
    sc = umbra.read_commonroad(SHAPES)
    rep = umbra.Replay(sc, umbra.RoadNetwork(sc))
    rep.step(2, [5.0, -1.75, 0.0, 8.0])
    obs = rep.observations()
    assert len(obs) == 3
    for o in obs:
        check_box(o, o["slot"])
    rep.step(3, [5.8, -1.75, 0.0, 8.0])
    assert rep.observations()[2]["length"] == 0 and not rep.observations()[2]["visible"]
