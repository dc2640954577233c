"""umbra.sweep on dask.distributed gives the table `umbra evaluate` gives.

A LocalCluster of 2 worker processes (the CLI's default, and one started
here whose scheduler address is passed, as for a cluster of machines) on a
few shipped and shared scenarios, a broken file, a copy and a file without a
planning problem: evaluate.csv equal to `umbra evaluate`'s but for the timing
columns, summary.json's counts and skipped files equal. Needs UMBRA_BINARY,
dask.distributed (Debian: python3-distributed) and the shared scenarios.
"""
import csv
import io
import json
import os
import subprocess
import sys

import pytest

import umbra
from umbra import sweep

SRC = os.environ.get("UMBRA_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
SHARED = os.environ.get("UMBRA_SHARED_DIR", os.path.join(SRC, "..", "shared"))
STEPS = 20
MODES = "ours,baseline"
# scenario, mode, outcome, reason, steps, min velocity, time to goal: the
# columns that do not depend on the machine's speed.
NON_TIMING = 7


def binary():
    b = os.environ.get("UMBRA_BINARY")
    if not b or not os.path.exists(b):
        pytest.skip("UMBRA_BINARY is not set to the umbra program")
    return b


@pytest.fixture(scope="module")
def scenario_set(tmp_path_factory):
    pytest.importorskip("distributed", reason="dask.distributed (Debian: python3-distributed)")
    s = os.path.join(SHARED, "scenarios")
    if not os.path.isdir(s):
        pytest.skip(f"no shared scenarios at {s}")
    d = tmp_path_factory.mktemp("set")
    os.symlink(os.path.join(SRC, "samples", "scenarios", "umbra_t_junction.xml"), d / "a.xml")
    os.symlink(os.path.join(s, "OcclusionAwareMotionPlanning", "T-Junction-left-turn.xml"), d / "b.xml")
    os.makedirs(d / "sub")
    os.symlink(os.path.join(s, "Frenetix-Occlusion", "scenario1.xml"), d / "sub" / "c.xml")
    os.symlink(os.path.join(s, "OcclusionAwareMotionPlanning", "T-Junction-left-turn.xml"), d / "sub" / "copy.xml")
    (d / "broken.xml").write_text('<commonRoad><lanelet id="1">\n')
    (d / "empty.xml").write_text('<?xml version="1.0"?>\n<commonRoad commonRoadVersion="2020a" '
                                 'timeStepSize="0.1"></commonRoad>\n')
    for name, profile in (("paper", "paper"), ("strict", "strict")):
        (d / f"{name}.yaml").write_text(f"profile: {profile}\n")
    return str(d)


def evaluate_cli(files, out, config):
    subprocess.run([binary(), "evaluate", *files, "--mode", MODES, "--steps", str(STEPS), "--jobs", "2",
                    "--config", config, "--out", out], check=True, capture_output=True)
    with open(os.path.join(out, "evaluate.csv"), newline="") as f:
        csv_text = f.read()
    with open(os.path.join(out, "summary.json")) as f:
        return csv_text, json.load(f)


def non_timing(text):
    return [row[:NON_TIMING] for row in csv.reader(io.StringIO(text))]


def test_sweep_cli_on_a_local_cluster_equals_evaluate(scenario_set, tmp_path):
    d = scenario_set
    out = str(tmp_path / "sweep")
    configs = [os.path.join(d, "paper.yaml"), os.path.join(d, "strict.yaml")]
    env = dict(os.environ)
    cmd = [sys.executable, "-m", "umbra.sweep", os.path.join(d, "a.xml"), d, "--mode", MODES, "--steps", str(STEPS),
           "--workers", "2", "--out", out] + [a for c in configs for a in ("--config", c)]
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "skipped " in r.stdout and "copy.xml: same content as" in r.stdout
    for c in configs:
        name = os.path.splitext(os.path.basename(c))[0]
        want_csv, want_sum = evaluate_cli([os.path.join(d, "a.xml"), d], str(tmp_path / f"eval_{name}"), c)
        with open(os.path.join(out, name, "evaluate.csv"), newline="") as f:
            got_csv = f.read()
        with open(os.path.join(out, name, "summary.json")) as f:
            got_sum = json.load(f)
        want, got = non_timing(want_csv), non_timing(got_csv)
        # a.xml twice (given, then in the directory: a copy), broken, b, empty (skipped), c, copy (skipped).
        assert len(want) == 1 + 4 * 2, want
        assert got == want
        assert got_sum == want_sum
        assert got_sum["modes"]["ours"]["outcomes"]["refused"] == 1


def test_sweep_api_on_a_scheduler_address(scenario_set, tmp_path):
    from distributed import LocalCluster

    d = scenario_set
    files = [os.path.join(d, "sub", "c.xml"), os.path.join(d, "b.xml"), os.path.join(d, "broken.xml")]
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        results = sweep.sweep(files, MODES.split(","), [sweep.Params(steps=STEPS)], scheduler=cluster.scheduler_address)
    assert len(results) == 1
    want_csv, want_sum = evaluate_cli(files, str(tmp_path / "eval"), os.path.join(d, "paper.yaml"))
    got_csv = sweep.csv_text(results[0])
    assert non_timing(got_csv) == non_timing(want_csv)
    assert [row[:2] for row in non_timing(got_csv)[1:]] == [[f, m] for f in files for m in MODES.split(",")]
    assert sweep.summary(results[0])["modes"] == want_sum["modes"]


def test_rows_follow_evaluates_order_whatever_the_completion_order():
    files = [("x.xml", ""), ("y.xml", "same content as x.xml"), ("z.xml", "")]
    modes = ["ours", "baseline"]
    params = [sweep.Params()]
    jobs = [sweep.Job(fi, mi, 0) for fi in (0, 2) for mi in range(2)]

    def result(job):
        path, mode = files[job.file_index][0], modes[job.mode_index]
        row = {"scenario": path, "mode": mode, "outcome": "timeout", "csv": f"{path},{mode}"}
        return {"file": path, "skipped": "", "rows": [row]}

    done = {j: result(j) for j in reversed(jobs)}  # completed last first
    r = sweep._collect(done, files, modes, params)[0]
    assert [x["csv"] for x in r.rows] == ["x.xml,ours", "x.xml,baseline", "z.xml,ours", "z.xml,baseline"]
    assert r.skipped == [("y.xml", "same content as x.xml")]


def test_bad_arguments_are_refused_before_any_job():
    with pytest.raises(ValueError, match="mode must be one of"):
        sweep.sweep(["x.xml"], ["fastest"])
    with pytest.raises(umbra.InputError, match="no such file or directory"):
        sweep.sweep(["/nonexistent/dir"], ["ours"])
    with pytest.raises(ValueError, match="mode must be"):
        umbra.evaluate_scenario("x.xml", ["fastest"])


def test_goal_weight_reaches_the_drive_and_bad_weights_are_refused():
    # Without the goal term the baseline creeps into the crossing pedestrian
    # of this file; with it (the default) it is through first (as evaluate's
    # --goal-weight, tests/cli_evaluate.sh).
    f = os.path.join(SHARED, "scenarios", "extra", "OSC_PedestrianCollision-1_1_T-1.xml")
    if not os.path.exists(f):
        pytest.skip("shared scenarios not found")
    off = umbra.evaluate_scenario(f, ["baseline"], goal_weight=0.0)
    on = umbra.evaluate_scenario(f, ["baseline"])
    assert off["rows"][0]["outcome"] == "ego_fault"
    assert on["rows"][0]["outcome"] == "goal"
    assert sweep.run_job(f, "baseline", sweep.Params(goal_weight=0.0))["rows"][0]["outcome"] == "ego_fault"
    with pytest.raises(ValueError, match="goal_weight"):
        umbra.evaluate_scenario(f, ["baseline"], goal_weight=-1.0)
    with pytest.raises(ValueError, match="goal_weight"):
        sweep.sweep([f], ["baseline"], [sweep.Params(goal_weight=float("inf"))])


def test_evaluate_scenario_refuses_an_unreadable_file_with_its_reason(tmp_path):
    p = tmp_path / "cut.xml"
    p.write_text('<commonRoad><lanelet id="1">\n')
    r = umbra.evaluate_scenario(str(p), ["ours", "baseline"])
    assert r["skipped"] == "" and [x["outcome"] for x in r["rows"]] == ["refused", "refused"]
    assert r["rows"][0]["reason"].startswith(f"{p}:")
    assert r["rows"][0]["csv"] == umbra.evaluation_csv_row(**{k: v for k, v in r["rows"][0].items() if k != "csv"})
    assert umbra.evaluation_csv_header().startswith("scenario,mode,outcome,reason,")


def test_retain_freed_memory_is_a_setting_of_glibc():
    # Debian's CPython runs on glibc: the setting is made (True), and again.
    assert umbra.retain_freed_memory() is True and umbra.retain_freed_memory() is True
