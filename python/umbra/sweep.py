"""umbra.sweep: ``umbra evaluate`` as (scenario x mode x parameter) jobs on dask.distributed.

Each job drives one scenario in one mode under one parameter set
(``umbra.evaluate_scenario``, the library call behind ``umbra evaluate``) on
a dask worker: a LocalCluster of worker processes by default, or the cluster
whose scheduler address is given. The results are gathered into the same
evaluate.csv (same columns, same bytes per row) and summary.json as
``umbra evaluate`` writes, in evaluate's order (files in collection order,
then modes in the order given) whatever order the jobs complete in.

    python3 -m umbra.sweep ../shared/scenarios --mode ours,baseline --workers 2 --out out/sweep
    python3 -m umbra.sweep DIR --scheduler tcp://10.0.0.1:8786 --out out/sweep

With several parameter sets (``--config A.yaml --config B.yaml``) each gets
its own folder, OUT/<name>/ (the YAML file's stem). docs/python.md, "Sweeps
on dask.distributed", says how to start a scheduler and workers on several
machines.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence, Tuple

from . import _umbra

MODES = ("ours", "notrack", "baseline", "omniscient", "frenetix-occlusion")
OUTCOMES = ("goal", "ego_fault", "struck", "timeout", "refused")
# Local worker processes when neither a scheduler nor a count is given.
DEFAULT_LOCAL_WORKERS = 2


@dataclass(frozen=True)
class Params:
    """One parameter set: what evaluate's --steps, --profile, --config and --goal-weight give."""

    name: str = "default"
    steps: int = -1
    profile: str = "paper"
    config_file: Optional[str] = None
    goal_weight: Optional[float] = None  # None: the planner's default


@dataclass(frozen=True)
class Job:
    """One drive: file index (collection order), mode index, parameter set index."""

    file_index: int
    mode_index: int
    param_index: int


@dataclass
class SweepResult:
    """One parameter set's outcome: rows in evaluate's order and the skipped files."""

    params: Params
    modes: Tuple[str, ...]
    rows: List[Dict[str, Any]]
    skipped: List[Tuple[str, str]]


def run_job(path: str, mode: str, params: Params) -> Dict[str, Any]:
    """The worker side: one scenario in one mode (one thread: a worker runs one job at a time)."""
    _umbra.retain_freed_memory()  # a worker loads one scenario after another (idempotent)
    extra = {} if params.goal_weight is None else {"goal_weight": params.goal_weight}
    return _umbra.evaluate_scenario(
        path, [mode], steps=params.steps, profile=params.profile, config_file=params.config_file, threads=1, **extra
    )


def _check_params(params: Sequence[Params], modes: Sequence[str]) -> None:
    """Bad modes, profiles or configs are the caller's mistake: raise before any job runs."""
    for m in modes:
        if m not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}, got '{m}'")
    names = [p.name for p in params]
    if len(set(names)) != len(names):
        raise ValueError(f"parameter set names must differ, got {names}")
    for p in params:
        if p.config_file is not None:
            _umbra.EngineConfig.from_yaml(p.config_file, p.profile)
        elif p.profile not in ("paper", "strict"):
            raise ValueError(f"profile must be paper or strict, got '{p.profile}'")
        if p.goal_weight is not None and not (0 <= p.goal_weight < float("inf")):
            raise ValueError(f"goal_weight must be a finite number >= 0, got {p.goal_weight}")


def _failed_job_rows(path: str, mode: str, error: BaseException) -> Dict[str, Any]:
    """A job whose worker died (killed, out of memory) is refused like an unreadable file."""
    row: Dict[str, Any] = {
        "scenario": path,
        "mode": mode,
        "outcome": "refused",
        "reason": f"{path}:0: the job failed: {type(error).__name__}: {error}",
        "steps": 0,
        "min_velocity_mps": 0.0,
        "time_to_goal_s": -1.0,
        "planning_us_p50": 0.0,
        "planning_us_p99": 0.0,
        "planning_us_max": 0.0,
    }
    row["csv"] = _umbra.evaluation_csv_row(**row)
    return {"file": path, "skipped": "", "rows": [row]}


def _run_jobs(client: Any, files: List[str], modes: Sequence[str], params: Sequence[Params], jobs: List[Job]) -> Dict[Job, Dict[str, Any]]:
    """Submits every job, waits for all, and returns each job's result (keyed, so order does not matter)."""
    from distributed import wait

    futures = [
        client.submit(run_job, files[j.file_index], modes[j.mode_index], params[j.param_index], pure=False)
        for j in jobs
    ]
    wait(futures)
    results: Dict[Job, Dict[str, Any]] = {}
    for job, fut in zip(jobs, futures):
        if fut.status == "finished":
            results[job] = fut.result()
        else:
            results[job] = _failed_job_rows(files[job.file_index], modes[job.mode_index], fut.exception())
    return results


def _collect(results: Dict[Job, Dict[str, Any]], files: List[Tuple[str, str]], modes: Sequence[str], params: Sequence[Params]) -> List[SweepResult]:
    """Rows in evaluate's order per parameter set: files in collection order, modes in the order given."""
    out = []
    for pi, p in enumerate(params):
        rows: List[Dict[str, Any]] = []
        skipped: List[Tuple[str, str]] = []
        for fi, (path, copy_of) in enumerate(files):
            if copy_of:
                skipped.append((path, copy_of))
                continue
            per_mode = [results[Job(fi, mi, pi)] for mi in range(len(modes))]
            if per_mode[0]["skipped"]:
                skipped.append((path, per_mode[0]["skipped"]))
                continue
            for r in per_mode:
                rows.extend(r["rows"])
        out.append(SweepResult(p, tuple(modes), rows, skipped))
    return out


def sweep(
    inputs: Sequence[str],
    modes: Sequence[str] = ("ours",),
    params: Sequence[Params] = (Params(),),
    scheduler: Optional[str] = None,
    workers: int = DEFAULT_LOCAL_WORKERS,
) -> List[SweepResult]:
    """Evaluates the files ``umbra evaluate INPUTS`` would, every mode under every parameter set.

    scheduler: a dask scheduler's address (tcp://HOST:8786); None starts a
    LocalCluster of ``workers`` processes, one thread each, for this call.
    Raises umbra.InputError for an input that does not exist, ValueError
    for a bad mode, profile or parameter set.
    """
    from distributed import Client, LocalCluster

    modes = list(dict.fromkeys(modes))  # repeated modes count once, as in evaluate
    _check_params(params, modes)
    files = _umbra.evaluation_files(list(inputs))
    jobs = [
        Job(fi, mi, pi)
        for pi in range(len(params))
        for fi, (_, copy_of) in enumerate(files)
        if not copy_of
        for mi in range(len(modes))
    ]
    paths = [f for f, _ in files]
    if scheduler is not None:
        with Client(scheduler) as client:
            results = _run_jobs(client, paths, modes, params, jobs)
    else:
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
            with Client(cluster) as client:
                results = _run_jobs(client, paths, modes, params, jobs)
    return _collect(results, files, modes, params)


def csv_text(result: SweepResult) -> str:
    """evaluate.csv's text: the header, then one line per row (the library's formatting)."""
    return "".join(line + "\n" for line in [_umbra.evaluation_csv_header()] + [r["csv"] for r in result.rows])


def _json_number(v: float) -> Any:
    """As evaluate's summary.json writes numbers: JSON has no infinity or NaN."""
    if math.isnan(v):
        return None
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return v


def _profile_of(params: Params) -> str:
    """The profile the parameters start from: a config file's own `profile:` key wins, as in evaluate."""
    if params.config_file is None:
        return params.profile
    return str(_umbra.EngineConfig.from_yaml(params.config_file, params.profile).profile)


def summary(result: SweepResult) -> Dict[str, Any]:
    """summary.json's content: per mode the count of each outcome and the success rate."""
    modes: Dict[str, Any] = {}
    for m in result.modes:
        counts = {o: 0 for o in OUTCOMES}
        rows = [r for r in result.rows if r["mode"] == m]
        for r in rows:
            counts[r["outcome"]] += 1
        rate = counts["goal"] / len(rows) if rows else 0.0
        modes[m] = {"scenarios": len(rows), "outcomes": counts, "success_rate": _json_number(rate)}
    skipped = [{"file": f, "reason": why} for f, why in result.skipped]
    return {"profile": _profile_of(result.params), "modes": modes, "skipped": skipped}


def _write_atomically(path: str, text: str) -> None:
    """Under a temporary name, renamed when complete: a failed write leaves no file that looks complete."""
    tmp = os.path.join(os.path.dirname(path), f".{os.path.basename(path)}.tmp-{os.getpid()}")
    try:
        with open(tmp, "w", encoding="utf-8", errors="replace", newline="") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def write_outputs(results: Sequence[SweepResult], out: str) -> List[str]:
    """OUT/evaluate.csv and OUT/summary.json (one parameter set), else OUT/<name>/ per set; the folders written."""
    dirs = []
    for r in results:
        d = out if len(results) == 1 else os.path.join(out, r.params.name)
        os.makedirs(d, exist_ok=True)
        _write_atomically(os.path.join(d, "evaluate.csv"), csv_text(r))
        _write_atomically(os.path.join(d, "summary.json"), json.dumps(summary(r), indent=2) + "\n")
        dirs.append(d)
    return dirs


def _parse(argv: Sequence[str]) -> argparse.Namespace:
    ap = argparse.ArgumentParser(
        prog="python3 -m umbra.sweep",
        description="umbra evaluate's jobs (scenario x mode x parameter set) on dask.distributed.",
    )
    ap.add_argument("inputs", nargs="+", help="CommonRoad files or directories (searched for *.xml, as evaluate)")
    ap.add_argument("--mode", action="append", default=[], help="ours (default), notrack, ...; repeatable or a comma list")
    ap.add_argument("--profile", default="paper", help="paper (default) or strict")
    ap.add_argument("--config", action="append", default=[], help="FILE.yaml, one parameter set each (repeatable)")
    ap.add_argument("--steps", type=int, default=-1, help="at most N steps per drive")
    ap.add_argument("--goal-weight", type=float, default=None, help="the planner's goal term weight (evaluate's --goal-weight)")
    ap.add_argument("--scheduler", default=None, help="a dask scheduler's address (default: a LocalCluster)")
    ap.add_argument("--workers", type=int, default=DEFAULT_LOCAL_WORKERS, help="LocalCluster worker processes")
    ap.add_argument("--out", default="out/sweep", help="output folder (default out/sweep)")
    return ap.parse_args(list(argv))


def main(argv: Optional[Sequence[str]] = None) -> int:
    """The CLI: exit 0 when written, 1 for a usage error, 2 for bad input or an output that cannot be written."""
    a = _parse(sys.argv[1:] if argv is None else argv)
    modes = [m for arg in a.mode for m in arg.split(",") if m] or ["ours"]
    params = [Params(os.path.splitext(os.path.basename(c))[0], a.steps, a.profile, c, a.goal_weight) for c in a.config]
    params = params or [Params("default", a.steps, a.profile, None, a.goal_weight)]
    try:
        results = sweep(a.inputs, modes, params, a.scheduler, a.workers)
        dirs = write_outputs(results, a.out)
    except _umbra.InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"error: {e.filename or a.out}: cannot write the output: {e.strerror}", file=sys.stderr)
        return 2
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    for r, d in zip(results, dirs):
        for f, why in r.skipped:
            print(f"skipped {f}: {why}")
        print(f"{r.params.name}: {len(r.rows)} rows; wrote {d}/evaluate.csv and summary.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
