"""What a replay measured: re-plan times, the replayed commands against the recorded
ones, the predicted clearance; ``replay.json``, ``replay.csv`` (one row per instant) and
``replay.png``, each written whole (temporary file, then renamed)."""

import csv
import io
import json
import math
import os
from collections import Counter
from pathlib import Path

import numpy as np

from npfield_ros1.bag.replay import COLUMNS
from npfield_ros1.plotting import save_figure


def _stats_ms(values) -> dict:
    v = 1e3 * np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    if not len(v):
        return {}
    return {"median": round(float(np.median(v)), 2), "p95": round(float(np.percentile(v, 95)), 2),
            "max": round(float(v.max()), 2)}


def _col(rows, name):
    return rows[:, COLUMNS.index(name)]


def replay_metrics(r) -> dict:
    rows = r.rows
    out = {"bag": r.bag, "planner": r.cfg.planner, "obstacles": r.cfg.obstacles, "control_instants": int(r.instants),
           "replayed": int(len(rows)), "skipped_instants": dict(sorted(r.skipped.items())),
           "skipped_spans": r.span_lines(), "notes": list(r.notes),
           "rejected_messages": dict(sorted(r.rejected.items())), "wall_s": round(r.wall_s, 2)}
    if not len(rows):
        return out
    out["instants_per_s"] = round(len(rows) / max(r.wall_s, 1e-9), 2)
    out["replan_ms"] = _stats_ms(_col(rows, "replan_s"))
    rec = _stats_ms(_col(rows, "replan_recorded_s"))
    if rec:
        out["replan_recorded_ms"] = rec
    dv, dw = _col(rows, "v") - _col(rows, "v_recorded"), _col(rows, "w") - _col(rows, "w_recorded")
    ok = np.isfinite(dv) & np.isfinite(dw)
    if ok.any():
        out["command_difference"] = {
            "compared": int(ok.sum()),
            "rms_v_mps": round(float(np.sqrt(np.mean(dv[ok] ** 2))), 4),
            "rms_w_radps": round(float(np.sqrt(np.mean(dw[ok] ** 2))), 4),
            "max_abs_v_mps": round(float(np.abs(dv[ok]).max()), 4),
            "max_abs_w_radps": round(float(np.abs(dw[ok]).max()), 4)}
    static, obst = _col(rows, "clearance_static"), _col(rows, "clearance_obstacles")
    both = np.fmin(static, obst)
    fin = np.isfinite(both)
    if fin.any():
        out["predicted_clearance_m"] = {"min": round(float(both[fin].min()), 3),
                                        "median": round(float(np.median(both[fin])), 3)}
        s, o = static[np.isfinite(static)], obst[np.isfinite(obst)]
        if len(s):
            out["predicted_clearance_m"]["static_min"] = round(float(s.min()), 3)
        if len(o):
            out["predicted_clearance_m"]["obstacles_min"] = round(float(o.min()), 3)
    out["fallback_share"] = round(float(_col(rows, "fallback").mean()), 3)
    out["statuses"] = dict(Counter(s.split(":")[0] for s in r.statuses).most_common())
    return out


def _write_text(path: Path, text: str) -> None:
    tmp = path.with_name(".%s.partial-%d" % (path.name, os.getpid()))
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def replay_csv(r) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(list(COLUMNS) + ["status"])
    for row, status in zip(r.rows, r.statuses):
        w.writerow(["%.9g" % v for v in row] + [status])
    return buf.getvalue()


def replay_figure(r, out, title=""):
    """The replayed commands against the recorded ones, the re-plan times, the predicted
    clearance, and the trajectory over the map with the replayed local plans."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from npfield_ros1.bag.report import _map_image

    rows = r.rows
    fig = plt.figure(figsize=(15, 8))
    gs = fig.add_gridspec(2, 3)
    ax_map = fig.add_subplot(gs[:, 0])
    ax_v, ax_w = fig.add_subplot(gs[0, 1]), fig.add_subplot(gs[0, 2])
    ax_t, ax_c = fig.add_subplot(gs[1, 1]), fig.add_subplot(gs[1, 2])
    if r.grid is not None:
        _map_image(ax_map, r.grid)
    t = _col(rows, "t") if len(rows) else np.zeros(0)
    if len(rows):
        ax_map.plot(_col(rows, "x"), _col(rows, "y"), "-", color="tab:blue", lw=1.5, label="recorded pose")
        for _, plan in r.plans:
            ax_map.plot(plan[:, 0], plan[:, 1], "-", color="tab:green", lw=0.8, alpha=0.8)
        ax_map.plot([], [], "-", color="tab:green", label="replayed local plans (1 s apart)")
        ax_map.legend(loc="upper right", fontsize=8)
        x, y = _col(rows, "x"), _col(rows, "y")
        pad = 2.0
        ax_map.set_xlim(x.min() - pad, x.max() + pad)
        ax_map.set_ylim(y.min() - pad, y.max() + pad)
    ax_map.set_aspect("equal")
    ax_map.set_title(title or Path(r.bag).name, fontsize=9)
    for ax, rec, rep, label in ((ax_v, "v_recorded", "v", "v [m/s]"), (ax_w, "w_recorded", "w", "ω [rad/s]")):
        if len(rows):
            ax.plot(t, _col(rows, rec), "-", color="0.4", lw=1.0, label="recorded")
            ax.plot(t, _col(rows, rep), "-", color="tab:orange", lw=1.0, label="replayed")
        ax.set_ylabel(label)
        ax.legend(loc="upper right", fontsize=8)
    if len(rows):
        ax_t.plot(t, 1e3 * _col(rows, "replan_s"), ".", ms=2, color="tab:orange", label="replayed")
        rec = _col(rows, "replan_recorded_s")
        if np.isfinite(rec).any():
            ax_t.plot(t, 1e3 * rec, ".", ms=2, color="0.4", label="recorded")
        both = np.fmin(_col(rows, "clearance_static"), _col(rows, "clearance_obstacles"))
        ax_c.plot(t, np.where(np.isfinite(both), both, np.nan), "-", color="tab:green", lw=1.0)
    ax_t.set_ylabel("re-plan time [ms]")
    ax_t.legend(loc="upper right", fontsize=8)
    ax_c.set_ylabel("predicted clearance [m]")
    for ax in (ax_t, ax_c):
        ax.set_xlabel("t [s]")
    fig.tight_layout()
    return save_figure(fig, out, dpi=80)


def write_replay_report(r, out_dir: Path, title: str = "") -> dict:
    """replay.json, replay.csv and replay.png in ``out_dir``; returns the metrics."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    m = replay_metrics(r)
    if r.out_bag:
        m["out_bag"] = r.out_bag
    _write_text(out_dir / "replay.csv", replay_csv(r))
    replay_figure(r, out_dir / "replay.png", title)
    _write_text(out_dir / "replay.json", json.dumps(m, indent=1, allow_nan=False, default=_finite) + "\n")
    return m


def _finite(v):
    return None if isinstance(v, float) and not math.isfinite(v) else str(v)
