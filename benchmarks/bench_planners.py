#!/usr/bin/env python3
"""Benchmark: Theta* on a 512 x 512 MovingAI map corner to corner, and the per-command
latency of MPPI (1000 samples x horizon 20) and CIAO* with 2 threads.

Writes benchmarks/results/planners.json. The street map comes from ../shared/maps when
present, else a generated 51.2 m city map of the same size.
"""

import json
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))

from npfield_ros1.geometry import MovingObstacle, ObstacleSet  # noqa: E402
from npfield_ros1.maps import GridMap, city_map, load_movingai  # noqa: E402
from npfield_ros1.planners import RobotState, World, create_planner  # noqa: E402


def theta_star():
    path = REPO.parent / "shared" / "maps" / "movingai" / "Boston_2_512.map"
    grid = load_movingai(path) if path.exists() else city_map(np.random.default_rng(0), 51.2, 0.1)
    p = create_planner("npfield_ros1/ThetaStar", {})
    free = np.argwhere(~p.inflated(grid))
    a = free[np.argmin(free.sum(1))]
    b = free[np.argmax(free.sum(1))]
    start, goal = ((a[1] + 0.5) * 0.1, (a[0] + 0.5) * 0.1), ((b[1] + 0.5) * 0.1, (b[0] + 0.5) * 0.1)
    p.make_plan(grid, start, goal)  # JIT warm-up (numba caches it on disk afterwards)
    ts = []
    for _ in range(5):
        t = time.perf_counter()
        r = p.make_plan(grid, start, goal)
        ts.append(time.perf_counter() - t)
    return {"map": path.name if path.exists() else "generated city 512x512", "success": r.success,
            "median_s": round(float(np.median(ts)), 3), "path_m": round(r.cost, 1), "vertices": len(r.path),
            "expansions": r.expansions}


def local(name, cfg):
    data = np.zeros((60, 120), np.int8)
    data[0, :] = data[-1, :] = 100
    grid = GridMap(data, 0.1)
    p = create_planner(name, cfg)
    p.set_plan([[1.0, 3.0], [11.0, 3.0]])
    world = World(grid, ObstacleSet([MovingObstacle(5.0, 1.5, 1.57, 0.0, 0.3)]))
    ts = []
    for k in range(120):
        st = RobotState(1.0 + 0.03 * k, 3.0, 0.0, 0.3)
        t = time.perf_counter()
        p.compute_velocity_commands(st, world)
        ts.append(time.perf_counter() - t)
    ts = np.array(ts[10:]) * 1e3
    return {"median_ms": round(float(np.median(ts)), 2), "p95_ms": round(float(np.percentile(ts, 95)), 2),
            "rate_hz": round(1000.0 / float(np.median(ts)), 1)}


def main():
    import torch

    torch.set_num_threads(2)
    res = {"theta_star": theta_star(),
           "mppi_1000x20": local("npfield_ros1/MPPI", {"mppi": {"samples": 1000, "horizon": 20}}),
           "ciao_star": local("npfield_ros1/CIAOStar", {})}
    print(json.dumps(res, indent=1))
    out = REPO / "benchmarks" / "results" / "planners.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=1) + "\n")


if __name__ == "__main__":
    main()
