"""A local planner driven through the navigation node's core (``Navigator``), so that the
benchmark's planners get what they get on a robot: global (re-)planning from where the
robot is, the goal test with its heading, move_base's patience, oscillation detection
and recovery behaviours, the same for every plugin."""

import math

import numpy as np

from npfield_ros1.navigation import ABORTED, RECOVERING, Navigator, NavigatorConfig


class NavigatedPlanner:
    """``set_plan`` / ``compute_velocity_commands`` as a plugin, answered by a Navigator
    whose goal is the plan's end (with the goal heading given, else the last segment's)."""

    def __init__(self, cfg: NavigatorConfig, global_planner, local_planner):
        self.nav = Navigator(cfg, global_planner, local_planner)
        self.local_planner = local_planner
        self.goal, self._pending = None, False

    def set_plan(self, path, goal_yaw=None):
        p = np.asarray(path, dtype=np.float64)
        if goal_yaw is None:
            d = p[-1] - p[-2] if len(p) > 1 else np.array([1.0, 0.0])
            goal_yaw = math.atan2(d[1], d[0])
        self.goal, self._pending = (float(p[-1, 0]), float(p[-1, 1]), float(goal_yaw)), True

    def compute_velocity_commands(self, state, world):
        if self._pending:
            self.nav.set_goal(self.goal, world.t)
            self._pending = False
        cmd, st = self.nav.step(world.t, (state.x, state.y, state.theta), (state.v, state.w), world.grid, world.grid,
                                world.obstacles, delay=world.delay)
        info = dict(st.info)
        if st.state == RECOVERING:
            info["status"] = "recovery:" + (self.nav.behavior.name if self.nav.behavior is not None else "")
        else:
            info["status"] = st.planner_status or st.state.lower()
        info["navigator"] = st.state
        if st.state == ABORTED:
            info["aborted"] = st.message
        return cmd, info

    def is_goal_reached(self, state) -> bool:
        return self.nav.state == "SUCCEEDED"
