#!/usr/bin/env python3
"""Benchmark: the ten development scenes (sim/scenarios.py, 5 scenes x 2 seeds) with every
local planner, and the MPC's re-plan latency split (crop, encode, solve) with 2 threads.
Runs through ``run_episode``: the scenario benchmark's simulator with true obstacle states
and compute time ignored (the scenario benchmark, ``npfield bench``, is the report).

Writes benchmarks/results/closed_loop.json. Usage:
  python benchmarks/bench_closed_loop.py [--seeds 2] [--planners NAME ...]
"""

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))

from npfield_ros1.planners import create_planner, planner_config  # noqa: E402
from npfield_ros1.sim import run_episode  # noqa: E402
from npfield_ros1.sim.scenarios import SCENARIOS, make_scenario  # noqa: E402

FOLDED = [[-0.5, -0.33], [0.5, -0.33], [0.5, 0.33], [-0.5, 0.33]]
PLANNERS = ["npfield_ros1/NPFieldDynamicMLP", "npfield_ros1/NPFieldStaticMLP", "npfield_ros1/NPFieldGPT",
            "npfield_ros1/MPPI", "npfield_ros1/CIAOStar"]


class Recorder:
    """Wraps a planner to keep each cycle's info (timing split, iterations, status)."""

    def __init__(self, inner):
        self.inner, self.infos = inner, []

    def __getattr__(self, k):
        return getattr(self.inner, k)

    def compute_velocity_commands(self, state, world):
        cmd, info = self.inner.compute_velocity_commands(state, world)
        self.infos.append({k: v for k, v in info.items() if k.startswith("time") or k in ("iterations", "status")})
        return cmd, info


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--planners", nargs="+", default=PLANNERS)
    args = ap.parse_args()
    import torch

    torch.set_num_threads(2)
    out = {}
    for name in args.planners:
        planner = Recorder(create_planner(name, planner_config(name, REPO / "config" / "planners.yaml")))
        episodes = []
        t0 = time.perf_counter()
        for scen in SCENARIOS:
            for seed in range(args.seeds):
                grid, start, goal, walkers = make_scenario(scen, seed)
                r = run_episode(planner, grid, start, goal, walkers, FOLDED, max_time=60)
                episodes.append({"scenario": scen, "seed": seed, "success": r.success, "collided": r.collided,
                                 "time": round(r.time, 1), "path_length": round(r.path_length, 2),
                                 "min_clearance_obstacles": round(min(r.min_clearance_obstacles, 99.0), 3),
                                 "message": r.message})
                print(name, scen, seed, episodes[-1], flush=True)
        # The MPC's cycles carry its timing split; a planner's other replies (no plan yet, a
        # route the footprint cannot drive) do not.
        timed = [i for i in planner.infos if "time_total" in i]
        res = {
            "episodes": episodes,
            "success_rate": float(np.mean([e["success"] for e in episodes])),
            "collision_rate": float(np.mean([e["collided"] for e in episodes])),
            "mean_time_success": float(np.mean([e["time"] for e in episodes if e["success"]] or [np.nan])),
            "wall_s": round(time.perf_counter() - t0, 1),
            "cycles": len(planner.infos),
        }
        if timed:
            for k in ("time_crop", "time_encode", "time_solve", "time_check", "time_total"):
                v = np.array([i[k] for i in timed]) * 1e3
                res[k + "_median_ms"] = round(float(np.median(v)), 2)
                res[k + "_p95_ms"] = round(float(np.percentile(v, 95)), 2)
            res["iterations_mean"] = float(np.mean([i["iterations"] for i in timed]))
            st = [i["status"] for i in planner.infos]
            res["status_counts"] = {s: st.count(s) for s in sorted(set(st))}
        out[name] = res
        print(name, json.dumps({k: v for k, v in res.items() if k != "episodes"}), flush=True)
    path = REPO / "benchmarks" / "results" / "closed_loop.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    old = json.loads(path.read_text()) if path.exists() else {}
    old.update(out)
    path.write_text(json.dumps(old, indent=1) + "\n")


if __name__ == "__main__":
    main()
