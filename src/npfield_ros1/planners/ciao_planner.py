"""``npfield_ros1/CIAOStar``: convex inner approximation MPC as a local-planner plugin.

Regions: at each stage's warm-start position p, the clearance field d (static SDF and the
moving obstacles predicted at that stage's time) is followed uphill from p while it keeps
growing at the unit rate, i.e. while the same obstacle stays the nearest; the ball there,
of radius d(centre), is free and contains p. The OCP keeps each covering circle inside its
stage's ball (radius shrunk by the circle's), with slack.
"""

from dataclasses import dataclass, field

import numpy as np

from npfield_ros1.geometry import covering_circles, reference_trajectory
from npfield_ros1.geometry.polygon import validate_polygon
from npfield_ros1.planners.base import LocalPlanner, RobotState, World
from npfield_ros1.planners.goal import GoalApproach, GoalConfig
from npfield_ros1.planners.local_common import (PathFollowerMixin, delayed, local_clearance, plugin_config,
                                                 velocity_command)


@dataclass
class CIAOPlannerConfig:
    ciao: "object" = None  # CIAOConfig, filled in from_config (keeps casadi out of config parsing)
    footprint: list = field(default_factory=lambda: [[-0.5, -0.33], [0.5, -0.33], [0.5, 0.33], [-0.5, 0.33]])
    circles: int = 3
    window_m: float = 6.0  # half-size of the local map crop [m]
    control_period: float = 0.1  # s between cycles (the goal law's step)
    delay_compensation: bool = True  # plan from the state the command meets (World.delay on), as the NPField plugins do
    grow_step: float = 0.05  # m per region-growth step
    grow_max: float = 1.5  # m the centre may move from the warm-start point
    goal: GoalConfig = field(default_factory=GoalConfig)


class ClearanceField:
    """d(points, t): distance [m] to the nearest static or predicted obstacle."""

    def __init__(self, sdf_m, origin, res, obstacles):
        self.sdf, self.origin, self.res, self.obstacles = sdf_m, origin, res, obstacles

    def __call__(self, pts, t: float) -> np.ndarray:
        pts = np.atleast_2d(pts)
        h, w = self.sdf.shape
        fx = np.clip((pts[:, 0] - self.origin[0]) / self.res - 0.5, 0, w - 1 - 1e-9)
        fy = np.clip((pts[:, 1] - self.origin[1]) / self.res - 0.5, 0, h - 1 - 1e-9)
        x0, y0 = fx.astype(int), fy.astype(int)
        tx, ty = fx - x0, fy - y0
        s = self.sdf
        d = (s[y0, x0] * (1 - tx) * (1 - ty) + s[y0, x0 + 1] * tx * (1 - ty)
             + s[y0 + 1, x0] * (1 - tx) * ty + s[y0 + 1, x0 + 1] * tx * ty)
        return np.minimum(d, self.obstacles.distance(pts, t))


def grow_region(field_fn, p, t, step, max_move):
    """Centre and radius of a free ball containing ``p`` (CIAO*'s growth along -grad)."""
    d0 = float(field_fn(p, t)[0])
    e = 0.02
    g = np.array([(field_fn(p + [e, 0], t)[0] - field_fn(p - [e, 0], t)[0]),
                  (field_fn(p + [0, e], t)[0] - field_fn(p - [0, e], t)[0])]) / (2 * e)
    norm = np.hypot(*g)
    if d0 <= 0 or norm < 1e-6:
        return np.array(p, float), max(d0, 0.0)
    u = g / norm
    c, r = np.array(p, float), d0
    moved = 0.0
    while moved + step <= max_move:
        cand = c + step * u
        d = float(field_fn(cand, t)[0])
        # Same nearest obstacle: the distance grows at (nearly) the unit rate.
        if d < r + 0.8 * step:
            break
        c, r, moved = cand, d, moved + step
    return c, min(r, d0 + moved)  # p stays inside: |p - c| = moved <= r - d0


class CIAOStarPlanner(PathFollowerMixin, LocalPlanner):
    def __init__(self, cfg: CIAOPlannerConfig):
        from npfield_ros1.mpc.ciao import CIAOSolver

        self.cfg = cfg
        poly = validate_polygon(cfg.footprint, "ciao.footprint")
        centres, r = covering_circles(poly, cfg.circles)
        self.goal = GoalApproach(cfg.goal, poly, cfg.ciao.limits, cfg.control_period)
        self.solver = CIAOSolver(cfg.ciao, centres, r)
        self._X = self._U = None

    @classmethod
    def from_config(cls, config, **_):
        from npfield_ros1.mpc.ciao import CIAOConfig

        return cls(plugin_config(config, CIAOPlannerConfig, "ciao", CIAOConfig, "ciao_planner"))

    def on_new_plan(self):
        self._X = self._U = None

    def _warm_start(self, x0, ref):
        n = self.cfg.ciao.horizon
        if self._X is None:
            return np.column_stack([x0, ref.T]), np.zeros((2, n))  # the reference itself
        X = np.column_stack([self._X[:, 1:], self._X[:, -1:]])  # shift by one stage
        X[:, 0] = x0
        U = np.column_stack([self._U[:, 1:], self._U[:, -1:]])
        return X, U

    def compute_velocity_commands(self, state: RobotState, world: World):
        self._need_plan()
        near_goal = self._goal_command(state, world)
        if near_goal is not None:
            return near_goal
        measured = state  # the command is the speed reached from the one measured now
        if self.cfg.delay_compensation:
            state, world = delayed(state, world)
        c = self.cfg.ciao
        x0 = state.as_array()
        ref = reference_trajectory(self.path, (state.x, state.y), c.speed, c.dt, c.horizon)
        sdf, origin = local_clearance(world.grid, (state.x, state.y), self.cfg.window_m)
        field_fn = ClearanceField(sdf, origin, world.grid.resolution, world.obstacles.nearest((state.x, state.y), 8))
        X_init, U_init = self._warm_start(x0, ref)
        centres, radii = np.zeros((c.horizon, 2)), np.zeros(c.horizon)
        for k in range(c.horizon):
            centres[k], radii[k] = grow_region(field_fn, X_init[:2, k + 1], (k + 1) * c.dt, self.cfg.grow_step,
                                               self.cfg.grow_max)
        X, U, S, ok, iters = self.solver.solve(x0, ref, centres, radii, X_init, U_init)
        if not ok or not np.all(np.isfinite(U)):
            # A failed solve never returns garbage: brake along the previous plan.
            self._X = self._U = None
            a = -min(c.limits.a_max, state.v / c.dt)
            return velocity_command(measured, a, 0.0, c.dt, c.limits), {
                "status": "solver_failed", "predicted": X.T, "iterations": iters}
        self._X, self._U = X, U
        cmd = velocity_command(measured, U[0, 0], U[1, 0], c.dt, c.limits)
        return cmd, {"status": "ok", "predicted": X[:, 1:].T, "reference": ref, "regions": (centres, radii),
                     "slack_max": float(S.max()), "iterations": iters}


__all__ = ["CIAOStarPlanner", "CIAOPlannerConfig", "grow_region", "ClearanceField"]
