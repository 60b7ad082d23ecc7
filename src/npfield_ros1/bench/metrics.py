"""Path-quality metrics of executed runs, as Bench-MR (OMPL's path metrics) defines them,
and their aggregation over a set.

* path length: the driven polyline's length [m].
* smoothness: over consecutive segments a, b of the path with turning angle alpha,
  sum (2 alpha / (|a| + |b|))^2 [1/m^2]. The driven trajectory is first resampled every
  ``spacing`` metres of arc length: at 50 Hz its segments are millimetres long, and a
  sub-millimetre wobble would dominate the sum.
* angle over length (AOL): the sum of absolute heading changes of the robot divided by
  the path length [rad/m]; turns in place count (they change the heading, not the path).
* safety distance: the smallest clearance of the exact footprint to static cells' squares
  and walkers' boxes over the run [m] (0 at a contact; runs end at their first contact).
"""

import math
from typing import Dict, List, Sequence

import numpy as np

from npfield_ros1.geometry import wrap_angle
from npfield_ros1.geometry.path import path_length, point_at


def resample(xy: np.ndarray, spacing: float = 0.1) -> np.ndarray:
    """(M, 2) points every ``spacing`` metres along the polyline (ends kept)."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    keep = np.concatenate([[True], np.hypot(*np.diff(xy, axis=0).T) > 1e-9])
    xy = xy[keep]
    if len(xy) < 2:
        return xy
    L = path_length(xy)
    s = np.append(np.arange(0.0, L, spacing), L)
    return point_at(xy, s)[:, :2]


def smoothness(xy: np.ndarray, spacing: float = 0.1) -> float:
    p = resample(xy, spacing)
    if len(p) < 3:
        return 0.0
    seg = np.diff(p, axis=0)
    n = np.hypot(*seg.T)
    ang = np.arctan2(seg[:, 1], seg[:, 0])
    alpha = np.abs(wrap_angle(np.diff(ang)))
    return float(np.sum((2.0 * alpha / (n[:-1] + n[1:])) ** 2))


def angle_over_length(theta: Sequence[float], length: float) -> float:
    th = np.asarray(theta, dtype=np.float64)
    if length <= 1e-9 or len(th) < 2:
        return 0.0
    return float(np.sum(np.abs(wrap_angle(np.diff(th)))) / length)


def run_metrics(trajectory: np.ndarray, spacing: float = 0.1) -> Dict[str, float]:
    """Length, smoothness and AOL of one run's (T, >=4) t, x, y, theta trajectory."""
    tr = np.asarray(trajectory, dtype=np.float64)
    if len(tr) < 2:
        return {"path_length": 0.0, "smoothness": 0.0, "aol": 0.0}
    L = path_length(tr[:, 1:3])
    return {"path_length": L, "smoothness": smoothness(tr[:, 1:3], spacing), "aol": angle_over_length(tr[:, 3], L)}


def _mean(v):
    v = [x for x in v if x is not None and math.isfinite(x)]
    return float(np.mean(v)) if v else math.nan


def summarise(runs: List[dict]) -> Dict[str, float]:
    """One planner's aggregate over runs (dicts as the runner writes them). Path metrics
    are means over the successful runs (Bench-MR reports them over solved instances);
    rates and the safety distance are over all runs."""
    n = len(runs)
    ok = [r for r in runs if r["outcome"] == "goal" and not r["collided"]]
    lat = np.concatenate([np.asarray(r["latencies_ms"], float) for r in runs]) if runs else np.zeros(0)
    walls = sum(r["collision_with"] in ("wall", "map_edge") for r in runs)
    walker = sum(r["collision_with"] == "walker" for r in runs)
    moving = sum(r["collided"] and (r.get("collision_speed") or 0.0) > 0.05 for r in runs)
    return {
        "runs": n,
        "success_rate": len(ok) / n if n else math.nan,
        "collision_rate": sum(r["collided"] for r in runs) / n if n else math.nan,
        "timeout_rate": sum(r["outcome"] == "timeout" for r in runs) / n if n else math.nan,
        "aborted_rate": sum(r["outcome"] == "aborted" for r in runs) / n if n else math.nan,
        "collisions_wall": walls,
        "collisions_walker": walker,
        "collisions_moving": moving,  # the robot faster than 0.05 m/s at the contact
        # walker contacts a manoeuvre could have escaped knowing the walkers' motion, and
        # those none could (bench.avoidability; runs without the test count in neither)
        "collisions_walker_avoidable": sum(r.get("collision_avoidable") is True for r in runs),
        "collisions_walker_unavoidable": sum(r.get("collision_avoidable") is False for r in runs),
        "time_to_goal": _mean([r["time"] for r in ok]),
        "planning_ms_median": float(np.median(lat)) if len(lat) else math.nan,
        "planning_ms_p95": float(np.percentile(lat, 95)) if len(lat) else math.nan,
        "path_length": _mean([r["path_length"] for r in ok]),
        "smoothness": _mean([r["smoothness"] for r in ok]),
        "aol": _mean([r["aol"] for r in ok]),
        "safety_distance": _mean([r["safety_distance"] for r in runs]),
        "safety_distance_min": float(min(r["safety_distance"] for r in runs)) if runs else math.nan,
    }
