#!/usr/bin/env python3
"""Run umbra on a T-junction from Python and plot what it tracks.

    ENV/bin/python samples/python/t_junction.py [SCENARIO] [--steps N] [--out DIR]   # umbra installed (docs/python.md)
    PYTHONPATH=build/python /usr/bin/python3 samples/python/t_junction.py ...          # the CMake tree

SCENARIO defaults to samples/scenarios/umbra_t_junction.xml (the reference's
is ../shared/scenarios/OcclusionAwareMotionPlanning/T-Junction-left-turn.xml).
The ego drives along its planning problem's route at its initial speed (at
least 1 m/s), the scenario's obstacles are fed to Engine.step as boxes.
Writes to DIR (default out/python):
  occluded_area.png  occluded area in sensor range over time, with tracking and
                     without (the memoryless baseline), and the phantom count;
  phantoms.png       the step with the most phantoms: road, visible and occluded
                     cells, obstacles, the ego, phantoms and their predictions.
"""
import argparse
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
try:
    import umbra  # noqa: E402
except ImportError:  # run from a checkout with the default build directory
    sys.path.insert(0, os.path.join(HERE, "..", "..", "build", "python"))
    import umbra  # noqa: E402


def box_outline(x, y, heading, length, width):
    c, s = math.cos(heading), math.sin(heading)
    pts = [(-length / 2, -width / 2), (length / 2, -width / 2), (length / 2, width / 2), (-length / 2, width / 2),
           (-length / 2, -width / 2)]
    return np.array([(x + c * px - s * py, y + s * px + c * py) for px, py in pts])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scenario", nargs="?", default=os.path.join(HERE, "..", "scenarios", "umbra_t_junction.xml"))
    ap.add_argument("--steps", type=int, default=None, help="at most N steps (default: until the route ends)")
    ap.add_argument("--out", default=os.path.join("out", "python"))
    args = ap.parse_args()

    try:
        sc = umbra.read_commonroad(args.scenario)
        net = umbra.RoadNetwork(sc)
        route = umbra.plan_route(net, sc)
    except umbra.InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    eng = umbra.Engine(net, dt=sc.dt, max_obstacles=max(1, sc.obstacle_count))
    eng.set_reference(route)

    x0, y0, _, v0 = sc.initial_state()
    v = max(1.0, v0)
    s0 = max(0.0, (route.project(x0, y0) or (0.0, 0.0))[0])
    steps = int((route.length - s0) / (v * sc.dt))
    if args.steps is not None:
        steps = min(steps, args.steps)

    t_s, occluded, memoryless, phantoms = [], [], [], []
    best = None  # (phantom count, step, snapshot)
    for t in range(steps):
        x, y, h = route.pose(s0 + v * sc.dt * t)
        ego = [x, y, h, v]
        obstacles = sc.obstacles_at(t)
        r = eng.step(ego, obstacles, step=t)
        t_s.append(t * sc.dt)
        occluded.append(r["occluded_area_m2"])
        memoryless.append(r["memoryless_occluded_area_m2"])
        phantoms.append(r["phantoms"])
        if best is None or r["phantoms"] > best[0]:
            best = (r["phantoms"], t, dict(ego=ego, obstacles=eng.observations(), agents=eng.phantoms(),
                                           visible=eng.visible_cells(), occluded=eng.occluded_cells()))
    os.makedirs(args.out, exist_ok=True)
    name = os.path.basename(args.scenario)

    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.plot(t_s, occluded, label="tracked occluded area (in range)", color="tab:red")
    ax.plot(t_s, memoryless, label="not visible now (memoryless)", color="tab:gray", linestyle="--")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("area (m²)")
    ax2 = ax.twinx()
    ax2.step(t_s, phantoms, where="post", color="tab:purple", label="phantoms")
    ax2.set_ylabel("phantoms")
    ax2.set_ylim(0, max(phantoms + [1]) + 1)
    lines = ax.get_legend_handles_labels()
    lines2 = ax2.get_legend_handles_labels()
    ax.legend(lines[0] + lines2[0], lines[1] + lines2[1], loc="upper right", fontsize=8)
    ax.set_title(f"{name}: occluded area over time")
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "occluded_area.png"), dpi=120)
    plt.close(fig)

    count, step, snap = best
    fig, ax = plt.subplots(figsize=(9, 8))
    for i in range(net.size):
        p = net.lane_polygon(i)
        ax.fill(p[:, 0], p[:, 1], color="0.92", edgecolor="0.6", linewidth=0.4, zorder=0)
    vis, occ = snap["visible"], snap["occluded"]
    ax.scatter(vis["x"], vis["y"], s=1.0, color="tab:green", alpha=0.3, linewidths=0, zorder=1, label="visible cells")
    ax.scatter(occ["x"], occ["y"], s=1.0, color="tab:red", alpha=0.5, linewidths=0, zorder=1, label="occluded cells")
    for o in snap["obstacles"]:
        b = box_outline(o["x"], o["y"], o["heading"], o["length"], o["width"])
        ax.plot(b[:, 0], b[:, 1], color="k", linestyle="-" if o["visible"] else ":", linewidth=1.2, zorder=3)
    ex, ey, eh, _ = snap["ego"]
    b = box_outline(ex, ey, eh, 4.5, 1.8)
    ax.fill(b[:, 0], b[:, 1], color="tab:blue", zorder=4, label="ego")
    pts = route.points
    ax.plot(pts[:, 0], pts[:, 1], color="tab:blue", linewidth=0.8, linestyle="--", zorder=2)
    for a in snap["agents"]:
        color = "tab:purple" if a["phantom"] else "tab:orange"
        b = box_outline(a["x"], a["y"], a["heading"], a["length"], a["width"])
        ax.fill(b[:, 0], b[:, 1], color=color, alpha=0.8, zorder=5)
        for pred in a["predictions"]:
            ax.plot(pred[:, 0], pred[:, 1], color=color, linewidth=0.8, zorder=5)
    ax.plot([], [], color="tab:purple", label="phantoms and predictions")
    ax.set_aspect("equal")
    ax.set_xlim(ex - 40, ex + 40)  # the ego's surroundings
    ax.set_ylim(ey - 25, ey + 40)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="lower left", fontsize=8, markerscale=20)
    ax.set_title(f"{name}: step {step}, {count} phantoms")
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "phantoms.png"), dpi=120)
    plt.close(fig)
    print(f"{name}: {steps} steps, max {max(phantoms + [0])} phantoms (step {step}), "
          f"summed occluded area {sum(occluded):.1f} m2; wrote {args.out}/occluded_area.png and phantoms.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
