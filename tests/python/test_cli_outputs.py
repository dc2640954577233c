"""Every JSON and CSV file the umbra program writes parses with Python's own
readers, also with infinities in the configuration and file names that hold
commas, quotes and bytes that are not UTF-8.

Needs UMBRA_BINARY (the umbra program); ctest's python_tests sets it.
"""
import csv
import json
import os
import shutil
import subprocess

import pytest

SRC = os.environ.get("UMBRA_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
TJ = os.path.join(SRC, "samples", "scenarios", "umbra_t_junction.xml")


def binary():
    b = os.environ.get("UMBRA_BINARY")
    if not b or not os.path.exists(b):
        pytest.skip("UMBRA_BINARY is not set to the umbra program")
    return b


def strict_json(path):
    """json.load that refuses NaN and Infinity (Python accepts them, JSON does not)."""
    def bad(name):
        raise ValueError(f"{path}: {name} is not JSON")
    with open(path, "rb") as f:
        return json.loads(f.read().decode("utf-8"), parse_constant=bad)


def odd_scenario(tmp_path):
    """The bundled scenario under a name with a comma, a quote and a byte that is not UTF-8."""
    d = os.path.join(os.fsencode(tmp_path), b"odd, \"dir\" \xff")
    os.makedirs(d)
    dst = os.path.join(d, b"scen,ario.xml")
    shutil.copy(TJ, dst)
    return d, dst


def run(args):
    p = subprocess.run([binary()] + args, capture_output=True)
    assert p.returncode == 0, p.stderr.decode(errors="replace")
    return p


def every_json(root):
    for dirpath, _, files in os.walk(root):
        for f in files:
            if f.endswith(b".json"):
                yield os.path.join(dirpath, f)


def test_run_summary_with_infinite_rmax_and_odd_name(tmp_path):
    d, scen = odd_scenario(tmp_path)
    cfg = os.path.join(d, b"c.yaml")
    with open(cfg, "w") as f:
        f.write("r_max: .inf\n")
    out = os.path.join(d, b"out")
    run([b"run", scen, b"--steps", b"3", b"--config", cfg, b"--out", out])
    j = strict_json(os.path.join(out, b"summary.json"))
    assert j["rmax"] == "inf" and float(j["rmax"]) == float("inf")
    assert j["scenario"].endswith("scen,ario.xml") and "\ufffd" in j["scenario"]
    # Numbers keep their digits (not 6 significant ones).
    assert j["road_area_m2"] != round(j["road_area_m2"], 2) and j["steps"] == 3
    with open(os.path.join(out, b"steps.csv"), newline="") as f:
        rows = list(csv.reader(f))
    assert len(rows) == 4 and all(len(r) == len(rows[0]) for r in rows)


def test_drive_and_reproduce_json(tmp_path):
    d, scen = odd_scenario(tmp_path)
    run([b"drive", scen, b"--steps", b"5", b"--rmax", b"inf", b"--out", os.path.join(d, b"drive")])
    j = strict_json(os.path.join(d, b"drive", b"summary.json"))
    assert j["rmax"] == "inf" and j["steps"] == 5 and isinstance(j["collision"], bool)
    run([b"reproduce", scen, b"--steps", b"4", b"--add-agent", b"bicycle,-1.75,14,5.5,35,-1.5708",
         b"--out", os.path.join(d, b"repro")])
    files = list(every_json(os.path.join(d, b"repro")))
    assert len(files) >= 18  # 9 runs at each of two cadences
    for f in files:
        strict_json(f)
    with open(os.path.join(d, b"repro", b"rmax.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["rmax"] for r in rows][-1] == "inf"


def test_compare_csv_quotes_a_path_with_a_comma(tmp_path):
    d, scen = odd_scenario(tmp_path)
    long_dir = os.path.join(d, b"x" * 200, b"y" * 200, b"z" * 200, b"w" * 200, b"v" * 200)
    os.makedirs(long_dir)
    long_scen = os.path.join(long_dir, b"a,b.xml")  # longer than 1,024 bytes
    shutil.copy(TJ, long_scen)
    out = os.path.join(d, b"cmp")
    run([b"compare", scen, long_scen, b"--steps", b"2", b"--out", out])
    with open(os.path.join(out, b"compare.csv"), newline="", encoding="utf-8", errors="surrogateescape") as f:
        rows = list(csv.reader(f))
    assert len(rows) == 3 and all(len(r) == len(rows[0]) for r in rows)
    assert os.fsencode(rows[1][0]) == scen and os.fsencode(rows[2][0]) == long_scen


def test_exports_read_back(tmp_path):
    """--export-areas: one visible and one occluded MultiPolygon per step whose
    areas match steps.csv; --export-commonroad: umbra validate reads the copy
    with its phantom obstacles; drive --solution: a CommonRoad solution."""
    import xml.etree.ElementTree as ET
    out = tmp_path / "r"
    geo, cr, sol = tmp_path / "a.geojson", tmp_path / "with.xml", tmp_path / "sol.xml"
    run(["run", TJ, "--steps", "12", "--out", str(out), "--export-areas", str(geo), "--export-commonroad", str(cr)])
    j = strict_json(geo)
    assert j["type"] == "FeatureCollection" and len(j["features"]) == 24
    with open(out / "steps.csv", newline="") as f:
        rows = {int(r["step"]): r for r in csv.DictReader(f)}
    for feat in j["features"]:
        p, g = feat["properties"], feat["geometry"]
        assert g["type"] == "MultiPolygon" and g["coordinates"]
        for poly in g["coordinates"]:
            for ring in poly:
                assert ring[0] == ring[-1] and len(ring) >= 4
        want = float(rows[p["step"]]["visible_area_m2" if p["kind"] == "visible" else "occluded_area_all_m2"])
        assert p["area_m2"] == pytest.approx(want, rel=0.01)
    p = subprocess.run([binary(), "validate", str(cr)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    n = int(p.stdout.split("phantom obstacles ")[1].split()[0])
    assert n == len(ET.parse(cr).getroot().findall("phantomObstacle")) and n > 0
    run(["drive", TJ, "--steps", "15", "--solution", str(sol)])
    root = ET.parse(sol).getroot()
    assert root.tag == "CommonRoadSolution" and root.get("benchmark_id").startswith("KS2:SM1:")
    states = root.find("ksTrajectory").findall("ksState")
    assert [int(s.find("time").text) for s in states] == list(range(15))


def test_geojson_areas_are_valid_shapely_geometries(tmp_path):
    """Every exported MultiPolygon is valid for shapely (no self-crossing
    rings, holes inside their shells), shapely's area is the one umbra wrote,
    and the visible and occluded areas of a step overlap only where lanelets
    overlap (a junction: a point seen in one lanelet's cell can lie in a cell
    of another lanelet that is partly unseen), well under 1 %."""
    geometry = pytest.importorskip("shapely.geometry")
    geo = tmp_path / "a.geojson"
    run(["run", TJ, "--steps", "8", "--export-areas", str(geo)])
    by_step = {}
    for feat in strict_json(geo)["features"]:
        g = geometry.shape(feat["geometry"])
        assert g.is_valid, feat["properties"]
        assert g.area == pytest.approx(feat["properties"]["area_m2"], rel=1e-9)
        by_step.setdefault(feat["properties"]["step"], {})[feat["properties"]["kind"]] = g
    assert len(by_step) == 8
    for kinds in by_step.values():
        both = kinds["visible"].intersection(kinds["occluded"]).area
        assert both < 0.01 * min(kinds["visible"].area, kinds["occluded"].area)
