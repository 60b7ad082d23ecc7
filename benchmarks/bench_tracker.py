#!/usr/bin/env python3
"""Benchmark: how well the tracker's constant-velocity tracks predict the scenario walkers.

The robot drives each scene's global path at a steady speed (no local planner: the
measurement is of the tracker, not of a planner's reactions), the simulated front laser
scans at its rate, and the package's tracker follows the walkers. At every scan, each
walking walker (faster than 0.2 m/s) within 6 m of the laser is matched to the nearest
confirmed track within 1.2 m. Reported, for tracks updated by that scan ("followed") and
for tracks coasting unseen:

* position and velocity error now;
* the error of the track extrapolated at constant velocity 1 s and 2 s ahead, against
  where the walker then is, next to the same extrapolation from the walker's *true*
  position and velocity ("oracle"): the part no constant-velocity tracker can remove
  (the walkers' turns);
* the share of walking walkers in range with no track (the laser's blind sector
  behind the robot, occlusions, track starts);
* the tracks' velocity std (the tracker's own covariance) against their errors.

Seeded: the scenes, the laser noise (one generator per scene) and the drive are fixed.
Writes benchmarks/results/tracker.json.
"""

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))

WALKING = 0.2  # m/s: slower walkers are standing (the closed-loop benchmark's rule)
RANGE = 6.0  # m from the laser: the MPC's walker_range
MATCH = 1.2  # m: a track farther than this from the walker is not its track
AHEAD = (1.0, 2.0)  # s of constant-velocity extrapolation


def _stats(a):
    a = np.asarray(a, dtype=float)
    if not len(a):
        return {"n": 0}
    return {"n": int(len(a)), "mean": round(float(a.mean()), 3), "median": round(float(np.median(a)), 3),
            "p90": round(float(np.percentile(a, 90)), 3)}


def _drive(path, speed, t):
    """(x, y, yaw) at time t driving ``path`` (K, 2) at ``speed`` from its start (stopping at its end)."""
    from npfield_ros1.geometry import point_at
    from npfield_ros1.geometry.path import path_length

    s = min(speed * t, path_length(path))
    # The heading of the chord over +-0.1 m, not point_at's segment heading: at a path
    # vertex it turns over 0.2 m of travel, as a driven base does, instead of jumping.
    a, b = point_at(path, [max(s - 0.1, 0.0), s + 0.1])[:, :2]
    x, y = point_at(path, [s])[0, :2]
    return float(x), float(y), math.atan2(b[1] - a[1], b[0] - a[0])


def scene_errors(scene, speed, out):
    from npfield_ros1.bench.runner import BenchConfig, _global_path
    from npfield_ros1.bench.scenes import scene_map
    from npfield_ros1.sim.perception import TrackerPerception
    from npfield_ros1.sim.walkers import Walker

    grid = scene_map(scene.map)
    plan = _global_path(scene, grid, BenchConfig())  # the path the closed-loop benchmark's planners get
    if not plan.success:
        return False
    path = np.asarray(plan.path, dtype=float)[:, :2]
    walkers = [Walker(w, i + 1) for i, w in enumerate(scene.walkers)]
    seed = sum(map(ord, scene.id))
    perception = TrackerPerception(grid, walkers, np.random.default_rng(seed))
    period = 1.0 / perception.laser.rate
    scans = []  # (t, tracks, true states (W, 4), laser xy)
    for k in range(int(round(scene.max_time / period))):
        t = k * period
        pose = _drive(path, speed, t)
        perception.tick(t, pose)
        truth = np.array([[o.x, o.y, o.vx, o.vy] for o in (w.obstacle(t) for w in walkers)])
        scans.append((t, list(perception.tracks), truth, pose[:2]))
    steps = {h: int(round(h / period)) for h in AHEAD}
    for k, (t, tracks, truth, xy) in enumerate(scans):
        for i, (x, y, vx, vy) in enumerate(truth):
            if math.hypot(vx, vy) < WALKING or math.hypot(x - xy[0], y - xy[1]) > RANGE:
                continue
            best = min(tracks, key=lambda tr: math.hypot(tr.x - x, tr.y - y), default=None)
            if best is None or math.hypot(best.x - x, best.y - y) > MATCH:
                out["missed"].append(1.0)
                continue
            out["missed"].append(0.0)
            kind = "coasting" if best.unseen > 0.5 * period else "followed"
            o = out[kind]
            o["position"].append(math.hypot(best.x - x, best.y - y))
            o["velocity"].append(math.hypot(best.vx - vx, best.vy - vy))
            o["velocity_std"].append(best.velocity_std)
            for h, n in steps.items():
                if k + n < len(scans):
                    fx, fy = scans[k + n][2][i][:2]
                    o["ahead_%gs" % h].append(math.hypot(best.x + best.vx * h - fx, best.y + best.vy * h - fy))
                    o["oracle_%gs" % h].append(math.hypot(x + vx * h - fx, y + vy * h - fy))
    return True


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", default=str(REPO / "benchmarks" / "scenarios" / "human.json"))
    ap.add_argument("--limit", type=int, default=30, help="first scenes of the set")
    ap.add_argument("--speed", type=float, default=0.4, help="m/s along the global path (the planners' speed)")
    ap.add_argument("--out", default=str(REPO / "benchmarks" / "results" / "tracker.json"))
    a = ap.parse_args(argv)
    from npfield_ros1.bench.scenes import load_scenes

    keys = ["position", "velocity", "velocity_std"] + ["%s_%gs" % (k, h) for h in AHEAD for k in ("ahead", "oracle")]
    raw = {"missed": [], "followed": {k: [] for k in keys}, "coasting": {k: [] for k in keys}}
    scenes = load_scenes(a.set)[: a.limit]
    used = sum(scene_errors(s, a.speed, raw) for s in scenes)
    res = {"set": Path(a.set).name, "scenes": used, "speed": a.speed,
           "missed_share": round(float(np.mean(raw["missed"])), 3) if raw["missed"] else None,
           "samples": len(raw["missed"])}
    for kind in ("followed", "coasting"):
        res[kind] = {k: _stats(v) for k, v in raw[kind].items()}
    Path(a.out).write_text(json.dumps(res, indent=1) + "\n")
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
