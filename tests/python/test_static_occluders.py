"""Static occluders from Python (python/bind_static.cpp, Engine.set_static_segments,
Engine.set_occupancy_grid): grids and point clouds written by the test, the
shadow of a wall on a straight road checked at specific cells.
"""

import numpy as np
import pytest

import umbra


def road():
    # 100 m x 8 m along x, |y| <= 4.
    return umbra.RoadNetwork.from_lanelets([{"id": 1, "left": [[-10, 4], [90, 4]], "right": [[-10, -4], [90, -4]]}])


def visible_at(eng, x, y):
    # Every cell within 1e-6 of the road's lattice nearest (x, y) in the visible set.
    allc = eng.visible_cells()
    d = np.hypot(allc["x"] - x, allc["y"] - y)
    return bool(d.size) and float(d.min()) < 0.18


def wall_grid():
    # 0.5 m cells from (15, -5): columns 10, 11 and rows (from the bottom) 8..11: x in [20, 21], y in [-1, 1].
    g = np.zeros((20, 20), dtype=np.int8)
    g[8:12, 10:12] = 100
    return g


def check_shadow(eng):
    assert visible_at(eng, 10, 0)
    assert not visible_at(eng, 40, 0)
    assert not visible_at(eng, 40, 1.6)
    assert visible_at(eng, 40, 2.6)


def test_occupancy_grid_segments_merge_a_wall():
    s = umbra.occupancy_grid_segments(wall_grid(), 0.5, origin=(15, -5))
    assert s.shape == (4, 2, 2)
    xs, ys = s[:, :, 0], s[:, :, 1]
    assert xs.min() == pytest.approx(20) and xs.max() == pytest.approx(21)
    assert ys.min() == pytest.approx(-1) and ys.max() == pytest.approx(1)
    with pytest.raises(ValueError):
        umbra.occupancy_grid_segments(np.zeros(4, dtype=np.int8), 0.5)
    with pytest.raises(ValueError):
        umbra.occupancy_grid_segments(wall_grid(), -1.0)


def test_engine_live_grid_and_static_segments():
    net = road()
    eng = umbra.Engine(net, max_obstacles=4)
    eng.set_occupancy_grid(wall_grid(), 0.5, origin=(15, -5), yaw=0.0, threshold=65)
    assert eng.static_segment_count == 4
    eng.step([0, 0, 0, 0])
    check_shadow(eng)
    eng.set_occupancy_grid(np.zeros((20, 20), dtype=np.int8), 0.5, origin=(15, -5))
    eng.step([0, 0, 0, 0])
    assert visible_at(eng, 40, 0)
    segs = umbra.occupancy_grid_segments(wall_grid(), 0.5, origin=(15, -5))
    eng.set_static_segments(segs.tolist())
    eng.step([0, 0, 0, 0])
    check_shadow(eng)
    eng.set_static_segments([])
    assert eng.static_segment_count == 0


def test_files_and_point_clouds(tmp_path):
    rows = wall_grid()[::-1]  # the image's first row is the map's top
    pix = np.where(rows == 100, 0, 254).astype(np.uint8)
    (tmp_path / "m.pgm").write_bytes(b"P5\n20 20\n255\n" + pix.tobytes())
    (tmp_path / "m.yaml").write_text("image: m.pgm\nresolution: 0.5\norigin: [15, -5, 0]\n")
    g = umbra.read_occupancy_grid(str(tmp_path / "m.yaml"))
    assert g["cells"].dtype == np.int8 and g["cells"].shape == (20, 20)
    assert np.array_equal(g["cells"], wall_grid())
    assert umbra.occupancy_grid_file_segments(str(tmp_path / "m.yaml")).shape == (4, 2, 2)
    # A wall of points x in (20, 21), y in (-1, 1), z in the band; as a binary PCD.
    ys = np.arange(-0.975, 1.0, 0.05)
    pts = np.array([[x, y, z] for x in np.arange(20.05, 21, 0.1) for y in ys for z in (1.0, 1.5, 2.0)])
    head = ("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH %d\nHEIGHT 1\n"
            "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS %d\nDATA binary\n" % (len(pts), len(pts))).encode()
    (tmp_path / "w.pcd").write_bytes(head + pts.astype(np.float32).tobytes())
    read = umbra.read_point_cloud(str(tmp_path / "w.pcd"))
    assert read.shape == pts.shape and np.allclose(read, pts, atol=1e-6)
    s = umbra.point_cloud_segments(pts)
    assert s.shape == (4, 2, 2)
    assert umbra.point_cloud_file_segments(str(tmp_path / "w.pcd")).shape == (4, 2, 2)
    assert umbra.point_cloud_segments(pts + [0, 0, 10]).shape == (0, 2, 2)
    eng = umbra.Engine(road(), max_obstacles=4)
    eng.set_static_segments(s)
    eng.step([0, 0, 0, 0])
    check_shadow(eng)
    (tmp_path / "bad.pcd").write_bytes(head[:-7] + b"binary_compressed\n")
    with pytest.raises(umbra.InputError, match="bad.pcd.*binary_compressed"):
        umbra.read_point_cloud(str(tmp_path / "bad.pcd"))
    with pytest.raises(umbra.InputError, match="nope.yaml"):
        umbra.read_occupancy_grid(str(tmp_path / "nope.yaml"))
