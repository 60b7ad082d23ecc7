"""Whether a walker contact could have been avoided at all: from the robot's state when the
planner was first told of that walker, is there a manoeuvre of the Husky base that keeps the
exact footprint clear of the map and of every walker's true future motion?

This judges the scene, not the planner: the manoeuvres know where the walkers will really
go (a planner only has their tracked velocity), so "unavoidable" is a strong statement
(no manoeuvre of the family escapes even with foresight) and "avoidable" a weak one (one
does, knowing the future). The family is open-loop and coarse: a command held for a while,
then a stop, or a turn in place then a straight drive, forwards or backwards, at the base's
limits (the shim's speed, rate and ramps). Contacts are tested every ``check_dt``; a finer
test could only turn "avoidable" into "unavoidable".

Why by hand: no library searches escape manoeuvres against a map and moving boxes.
"""

import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from npfield_ros1.bench.errors import BenchError
from npfield_ros1.geometry import ObstacleSet, transform_points
from npfield_ros1.husky import HuskyShimConfig
from npfield_ros1.maps import GridMap
from npfield_ros1.potential import FootprintChecker


@dataclass
class AvoidabilityConfig:
    check_dt: float = 0.04  # s between contact tests: 0.1 m of relative motion at 2.4 m/s closing speed
    after_contact: float = 3.0  # s past the recorded contact a manoeuvre must stay clear (the walker has passed)
    speeds: Sequence[float] = (-1.0, -0.5, 0.0, 0.5, 1.0)  # m/s commanded (the base's 1.0 m/s either way)
    rates: Sequence[float] = (-2.0, -1.0, 0.0, 1.0, 2.0)  # rad/s commanded (the base's 2.0)
    holds: Sequence[float] = (0.5, 1.0, 1.5, 2.0, 3.0, 5.0)  # s a command is held before the stop
    turns: Sequence[float] = (0.4, 0.8, 1.2)  # s of a turn in place at full rate before a straight drive
    drives: Sequence[float] = (1.0, 2.0)  # s of that drive, at full speed, then the stop

    def __post_init__(self):
        if not (self.check_dt > 0 and self.after_contact >= 0):
            raise BenchError("avoidability: check_dt must be positive and after_contact >= 0")


def manoeuvres(cfg: AvoidabilityConfig):
    """(M, 2) phase-1 commands, (M,) their hold [s], (M, 2) phase-2 commands, (M,) hold [s];
    both phases end in a stop (command 0) held to the end."""
    rows = []
    for v in cfg.speeds:
        for w in cfg.rates:
            for h in cfg.holds:
                rows.append((v, w, h, 0.0, 0.0, 0.0))
    top_v, top_w = max(abs(s) for s in cfg.speeds), max(abs(r) for r in cfg.rates)
    for w in (-top_w, top_w):
        for turn in cfg.turns:
            for v in (-top_v, top_v):
                for d in cfg.drives:
                    rows.append((0.0, w, turn, v, 0.0, d))
    a = np.array(rows, dtype=np.float64)
    return a[:, 0:2], a[:, 2], a[:, 3:5], a[:, 5]


def rollout(state, duration: float, cfg: AvoidabilityConfig, base: HuskyShimConfig = HuskyShimConfig()):
    """Poses (M, T, 3) at t = check_dt, 2 check_dt, .. duration of every manoeuvre from
    ``state`` (x, y, theta, v, w), the speeds ramped at the base's limits."""
    u1, h1, u2, h2 = manoeuvres(cfg)
    m = len(h1)
    steps = max(1, int(math.ceil(duration / cfg.check_dt)))
    sub = 4  # integration sub-steps per check: 10 ms at check_dt 0.04, finer than the base's 50 Hz
    dt = cfg.check_dt / sub
    x = np.full(m, float(state[0]))
    y = np.full(m, float(state[1]))
    th = np.full(m, float(state[2]))
    v = np.full(m, float(state[3]))
    w = np.full(m, float(state[4]) if len(state) > 4 else 0.0)
    out = np.empty((m, steps, 3))
    t = 0.0
    for k in range(steps):
        for _ in range(sub):
            phase1 = t < h1
            phase2 = ~phase1 & (t < h1 + h2)
            cmd = np.where(phase1[:, None], u1, np.where(phase2[:, None], u2, 0.0))
            cv = np.clip(cmd[:, 0], -base.max_v, base.max_v)
            cw = np.clip(cmd[:, 1], -base.max_w, base.max_w)
            v = v + np.clip(cv - v, -base.max_a * dt, base.max_a * dt)
            w = w + np.clip(cw - w, -base.max_alpha * dt, base.max_alpha * dt)
            x = x + v * dt * np.cos(th + 0.5 * w * dt)
            y = y + v * dt * np.sin(th + 0.5 * w * dt)
            th = th + w * dt
            t += dt
        out[:, k, 0], out[:, k, 1], out[:, k, 2] = x, y, th
    return out


def escape_exists(grid: GridMap, footprint, state, t0: float, t_end: float, walkers,
                  cfg: AvoidabilityConfig = AvoidabilityConfig()) -> bool:
    """Whether a manoeuvre from ``state`` at time t0 keeps the footprint clear of the map's
    cells and outside and of every walker (objects with ``obstacle(t)``, their true motion)
    up to t_end."""
    if t_end <= t0:
        raise BenchError("avoidability: t_end %.2f must follow t0 %.2f" % (t_end, t0))
    poses = rollout(state, t_end - t0, cfg)  # (M, T, 3)
    m, steps = poses.shape[:2]
    alive = FootprintChecker(footprint).clear(grid, poses.reshape(-1, 3)).reshape(m, steps).all(axis=1)
    poly = np.asarray(footprint, dtype=np.float64)
    for k in range(steps):
        if not alive.any():
            return False
        t = t0 + (k + 1) * cfg.check_dt
        obs = ObstacleSet([wk.obstacle(t) for wk in walkers])
        idx = np.nonzero(alive)[0]
        fp = transform_points(poly, poses[idx, k])  # (A, K, 2)
        d = obs.footprint_distances(fp, np.zeros(len(idx)))
        alive[idx[d <= 0.0]] = False
    return bool(alive.any())


def contact_avoidable(grid: GridMap, footprint, trajectory, walkers, first_told: Optional[float], t_contact: float,
                      cfg: AvoidabilityConfig = AvoidabilityConfig()) -> Optional[bool]:
    """For a walker contact at t_contact: None when the planner was never told of the
    walker; else whether a manoeuvre from the robot's state at the first call that knew of
    it (trajectory rows t, x, y, theta, v, w) escapes every walker until after_contact
    past the contact."""
    if first_told is None or not math.isfinite(first_told):
        return None
    traj = np.asarray(trajectory, dtype=np.float64)
    i = int(np.searchsorted(traj[:, 0], first_told - 1e-9))
    if i >= len(traj):
        raise BenchError("avoidability: no trajectory row at or after t = %.2f" % first_told)
    row = traj[i]
    return escape_exists(grid, footprint, row[1:6], float(row[0]), t_contact + cfg.after_contact, walkers, cfg)
