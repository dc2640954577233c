"""umbra.read_lanelet2: the shared Lanelet2 maps into a Scenario and
occluder segments that RoadNetwork and Engine take as they are."""
import os

import pytest

import umbra

MAPS = os.path.join(os.environ.get("UMBRA_SHARED_DIR", ""), "maps", "lanelet2")
EXAMPLE = os.path.join(MAPS, "mapping_example.osm")

pytestmark = pytest.mark.skipif(not os.path.exists(EXAMPLE), reason="shared Lanelet2 maps not found")


def test_mapping_example():
    sc, segments = umbra.read_lanelet2(EXAMPLE)
    # 371 relations type=lanelet; walls, fences and building multipolygons
    # hold 104 segments (counted with xml.etree on the raw file).
    assert sc.lanelet_count == 371
    assert sc.version == "lanelet2"
    assert len(segments) == 104
    assert all(len(s) == 2 and len(s[0]) == 2 for s in segments)
    net = umbra.RoadNetwork(sc)
    assert net.size == 371


def test_projection_argument():
    _, local = umbra.read_lanelet2(EXAMPLE, origin=(49.0, 8.42))
    _, utm = umbra.read_lanelet2(EXAMPLE, projection="utm")
    assert len(local) == len(utm) == 104
    assert abs(utm[0][0][1]) > 5e6  # northing near 49° N, metres
    with pytest.raises(ValueError):
        umbra.read_lanelet2(EXAMPLE, projection="mercator")
    with pytest.raises(umbra.InputError):
        umbra.read_lanelet2(os.path.join(os.environ.get("UMBRA_SOURCE_DIR", ""), "README.md"))
