"""Pieces the local-planner plugins share: the path, goal test, local map crop, commands."""

import math
from dataclasses import replace
from typing import Optional

import numpy as np

from npfield_ros1.config import from_dict
from npfield_ros1.geometry import ObstacleSet, validate_path
from npfield_ros1.geometry.kinematics import exact_step
from npfield_ros1.maps import GridMap, crop_cells
from npfield_ros1.planners.base import RobotState, VelocityCommand, World
from npfield_ros1.planners.errors import PlannerError
from npfield_ros1.planners.goal import GoalApproach
from npfield_ros1.potential import occupancy_mask, sdf_cells


class PathFollowerMixin:
    """set_plan / is_goal_reached and the final approach common to every local planner.
    A plugin sets ``self.goal`` (a :class:`GoalApproach`) in its constructor and asks
    :meth:`_goal_command` first in each cycle."""

    path = None
    goal: GoalApproach = None

    def set_plan(self, path, goal_yaw: Optional[float] = None) -> None:
        """path (N, 2) map frame [m]; goal_yaw: the goal's heading [rad], None for any."""
        try:
            self.path = validate_path(path)
        except ValueError as exc:
            raise PlannerError("set_plan: %s" % exc) from None
        if goal_yaw is not None and not math.isfinite(goal_yaw):
            raise PlannerError("set_plan: goal_yaw must be finite, got %r" % goal_yaw)
        self.goal.reset(self.path, goal_yaw)
        self.on_new_plan()

    def on_new_plan(self):
        pass

    def is_goal_reached(self, state: RobotState) -> bool:
        return self.goal.reached(state)

    def _need_plan(self):
        if self.path is None:
            raise PlannerError("compute_velocity_commands called before set_plan")

    def _goal_command(self, state: RobotState, world):
        """(VelocityCommand, info) of the goal law near the goal, else None."""
        out = self.goal.command(state, world.grid, world.obstacles)
        if out is None:
            return None
        v, w, info = out
        return VelocityCommand(v, w), info


def plugin_config(config, cfg_cls, inner_key: str, inner_cls, where: str):
    """A plugin's config from a mapping: the optimiser's own section (``inner_key``) parsed
    into ``inner_cls`` (imported by the caller, so torch/casadi load only when chosen)."""
    if isinstance(config, cfg_cls):
        return config
    config = dict(config)
    inner = from_dict(inner_cls, config.pop(inner_key, {}) or {}, inner_key)
    cfg = from_dict(cfg_cls, config, where)
    setattr(cfg, inner_key, inner)
    return cfg


def local_clearance(grid: GridMap, centre, half_size_m: float, unknown_is_occupied: bool = True):
    """Crop a square window around ``centre`` (outside the map = occupied) and return the
    clearance field [m] (SDF in metres) with its origin (map frame) and resolution."""
    res = grid.resolution
    n = int(math.ceil(2 * half_size_m / res))
    c0 = int(math.floor((centre[0] - half_size_m - grid.origin[0]) / res))
    r0 = int(math.floor((centre[1] - half_size_m - grid.origin[1]) / res))
    window = crop_cells(grid, r0, c0, n, n)
    sdf = sdf_cells(occupancy_mask(window.data, unknown_is_occupied)).astype(np.float64) * res
    origin = window.origin
    return np.where(np.isfinite(sdf), sdf, 1e3), origin


def delayed(state: RobotState, world: World):
    """(state, world) as they will be when this cycle's command reaches the base,
    ``world.delay`` seconds on: the robot driven on at its current (v, omega) meanwhile
    (the base keeps executing the previous command), the tracked obstacles moved on at
    their velocities, the clock advanced. A plan made from "now" starts with a stage the
    base never executes, and at 1 m/s a 0.1 s delay is 10 cm of a walker's approach."""
    d = float(world.delay)
    if not (d > 0.0 and math.isfinite(d)):
        return state, world
    x, y, th, _ = exact_step(state.as_array(), (0.0, state.w), d)  # the arc at constant (v, omega)
    moved = ObstacleSet([o.moved_on(d) for o in world.obstacles.obstacles])
    return (RobotState(float(x), float(y), math.atan2(math.sin(th), math.cos(th)), state.v, state.w),
            replace(world, obstacles=moved, t=world.t + d, delay=0.0))


def velocity_command(state: RobotState, a: float, w: float, dt: float, limits) -> VelocityCommand:
    """The (v, omega) to send after applying acceleration ``a`` for ``dt``, within limits."""
    v = min(max(state.v + a * dt, limits.v_min), limits.v_max)
    return VelocityCommand(float(v), float(min(max(w, -limits.w_max), limits.w_max)))
