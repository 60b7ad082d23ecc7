"""What a recorded run looks like and measures: the executed trajectory over the map
with the predicted potential, an animation of the re-plans with the predicted horizon,
and a metrics summary. Used by ``make demo`` and ``npfield bag report``."""

import json
import math
from pathlib import Path

import numpy as np

from npfield_ros1.geometry import rectangle_polygon, transform_points
from npfield_ros1.plotting import save_animation, save_figure

WALKER = (0.7, 0.5)  # m: the box drawn for a walker (the tracker's and simulator's default)
GOAL_STATES = {3: "SUCCEEDED", 4: "ABORTED", 2: "PREEMPTED", 8: "RECALLED", 5: "REJECTED"}


def metrics(run) -> dict:
    """Result, time to goal, distance driven, minimum clearance, re-plan and end-to-end
    latency, fallback share (what the stats and ground truth in the bag hold)."""
    out = {"result": None, "result_text": "", "collision": bool(run.collision)}
    if getattr(run, "skipped", None):
        out["skipped"] = list(run.skipped)  # a damaged bag: what could not be read
    if run.results:
        t_res, status, text = run.results[-1]
        out["result"], out["result_text"] = GOAL_STATES.get(status, str(status)), text
    moving = [s for s in run.states if s[1] == "CONTROLLING"]
    if moving and run.results:
        out["time_to_goal_s"] = round(run.results[-1][0] - moving[0][0], 2)
    if len(run.pose) > 1:
        out["distance_m"] = round(float(np.hypot(*np.diff(run.pose[:, 1:3], axis=0).T).sum()), 2)
    if len(run.clearance):
        out["min_clearance_m"] = round(float(run.clearance[:, 1].min()), 3)
    if len(run.stats):
        lat, solve = 1e3 * run.stats[:, 1], 1e3 * run.stats[:, 2]
        out["end_to_end_latency_ms"] = {"median": round(float(np.median(lat)), 1),
                                        "p95": round(float(np.percentile(lat, 95)), 1)}
        out["replan_ms"] = {"median": round(float(np.median(solve)), 1), "p95": round(float(np.percentile(solve, 95)), 1)}
        out["fallback_share"] = round(float(run.stats[:, 4].mean()), 3)
        out["cycles"] = int(len(run.stats))
    return out


def _map_image(ax, grid):
    h, w = grid.data.shape
    ext = (grid.origin[0], grid.origin[0] + w * grid.resolution, grid.origin[1], grid.origin[1] + h * grid.resolution)
    img = np.where(grid.data >= 50, 0.0, np.where(grid.data < 0, 0.6, 1.0))
    ax.imshow(img, cmap="gray", vmin=0, vmax=1, origin="lower", extent=ext, interpolation="nearest")
    return ext


def _walkers_at(run, t):
    """The newest walker states at or before t, (M, 4)."""
    best = None
    for tw, arr in run.walkers:
        if tw <= t:
            best = arr
        else:
            break
    return best if best is not None else np.zeros((0, 4))


def trajectory_figure(run, footprint, out, title=""):
    """Executed trajectory (footprints every ~1 s) over the map, walkers' tracks; next to
    it the newest predicted potential (the model's view around the robot)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    panels = 2 if run.potential is not None else 1
    fig, axes = plt.subplots(1, panels, figsize=(8 * panels, 8), squeeze=False)
    ax = axes[0, 0]
    if run.grid is not None:
        _map_image(ax, run.grid)
    for tw, arr in run.walkers[::5]:
        ax.plot(arr[:, 0], arr[:, 1], ".", color="tab:red", ms=2)
    if len(run.pose):
        ax.plot(run.pose[:, 1], run.pose[:, 2], "-", color="tab:blue", lw=1.5, label="robot (ground truth)")
        step = max(1, int(round(len(run.pose) / max(run.pose[-1, 0] - run.pose[0, 0], 1e-9))))  # ~1 s
        for row in run.pose[::step]:
            ax.add_patch(Polygon(transform_points(np.asarray(footprint), row[1:4]), closed=True, fill=False,
                                 ec="tab:blue", lw=0.5))
        ax.legend(loc="upper right")
    ax.set_title(title)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if panels == 2:
        ax2 = axes[0, 1]
        p = run.potential
        h, w = p.data.shape
        ext = (p.origin[0], p.origin[0] + w * p.resolution, p.origin[1], p.origin[1] + h * p.resolution)
        im = ax2.imshow(np.clip(p.data, 0, 100) / 100.0, cmap="magma", origin="lower", extent=ext, vmin=0, vmax=1)
        fig.colorbar(im, ax=ax2, label="predicted potential J")
        ax2.set_title("predicted potential at %.1f s" % (p.stamp - (run.pose[0, 0] if len(run.pose) else 0.0)))
        ax2.set_xlabel("x [m]")
    return save_figure(fig, out, dpi=80)


def replan_animation(run, footprint, out, period: float = 0.5, half: float = 4.0, max_frames: int = 240):
    """GIF: every ``period`` s the robot's surroundings (``half`` m each way), its
    footprint, the plan it had just made (footprints along the predicted horizon) and the
    walkers. Written atomically."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation
    from matplotlib.patches import Polygon

    if not run.local_plans or not len(run.pose):
        return None
    t0, t1 = run.pose[0, 0], run.pose[-1, 0]
    times = np.arange(t0, t1, period)[:max_frames]
    fig, ax = plt.subplots(figsize=(5, 5))
    box = rectangle_polygon(*WALKER)
    fp = np.asarray(footprint)
    plan_t = np.array([p[0] for p in run.local_plans])

    def frame(t):
        ax.clear()
        i = min(int(np.searchsorted(run.pose[:, 0], t)), len(run.pose) - 1)
        x, y, yaw = run.pose[i, 1:4]
        if run.grid is not None:
            _map_image(ax, run.grid)
        j = int(np.searchsorted(plan_t, t, side="right")) - 1
        if j >= 0:
            for q in run.local_plans[j][1]:
                ax.add_patch(Polygon(transform_points(fp, q), closed=True, fill=False, ec="tab:green", lw=0.6))
        ax.add_patch(Polygon(transform_points(fp, (x, y, yaw)), closed=True, fc="tab:blue", alpha=0.7))
        for wx, wy, vx, vy in _walkers_at(run, t):
            ax.add_patch(Polygon(transform_points(box, (wx, wy, math.atan2(vy, vx))), closed=True, fc="tab:red",
                                 alpha=0.7))
        ax.set_xlim(x - half, x + half)
        ax.set_ylim(y - half, y + half)
        ax.set_title("t = %.1f s" % (t - t0))
        ax.set_aspect("equal")

    return save_animation(FuncAnimation(fig, frame, frames=times), fig, out, int(round(1.0 / period)))


def write_report(run, footprint, out_dir, title="") -> dict:
    """trajectory.png, replans.gif and metrics.json in ``out_dir``; returns the metrics."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    m = metrics(run)
    trajectory_figure(run, footprint, out_dir / "trajectory.png", title)
    replan_animation(run, footprint, out_dir / "replans.gif")
    (out_dir / "metrics.json").write_text(json.dumps(m, indent=1) + "\n")
    return m
