"""``npfield_ros1/MPPI``: the MPPI baseline as a local-planner plugin."""

from dataclasses import dataclass, field

import numpy as np

from npfield_ros1.geometry import covering_circles, reference_trajectory
from npfield_ros1.geometry.polygon import validate_polygon
from npfield_ros1.planners.base import LocalPlanner, RobotState, World
from npfield_ros1.planners.goal import GoalApproach, GoalConfig
from npfield_ros1.planners.local_common import (PathFollowerMixin, delayed, local_clearance, plugin_config,
                                                 velocity_command)


@dataclass
class MPPIPlannerConfig:
    mppi: "object" = None  # MPPIConfig, filled in from_config (keeps torch out of config parsing)
    footprint: list = field(default_factory=lambda: [[-0.5, -0.33], [0.5, -0.33], [0.5, 0.33], [-0.5, 0.33]])
    circles: int = 3  # covering circles of the footprint
    window_m: float = 6.0  # half-size of the local map crop: covers the 5 s horizon at 0.5 m/s
    control_period: float = 0.1  # s between cycles (the goal law's step)
    delay_compensation: bool = True  # plan from the state the command meets (World.delay on), as the NPField plugins do
    goal: GoalConfig = field(default_factory=GoalConfig)


class MPPIPlanner(PathFollowerMixin, LocalPlanner):
    def __init__(self, cfg: MPPIPlannerConfig):
        from npfield_ros1.mppi import MPPIController  # torch stays behind this import

        self.cfg = cfg
        self.ctl = MPPIController(cfg.mppi)
        poly = validate_polygon(cfg.footprint, "mppi.footprint")
        self._circles, self._radius = covering_circles(poly, cfg.circles)
        self.goal = GoalApproach(cfg.goal, poly, cfg.mppi.limits, cfg.control_period)

    @classmethod
    def from_config(cls, config, **_):
        from npfield_ros1.mppi import MPPIConfig

        return cls(plugin_config(config, MPPIPlannerConfig, "mppi", MPPIConfig, "mppi_planner"))

    def on_new_plan(self):
        self.ctl.reset()

    def compute_velocity_commands(self, state: RobotState, world: World):
        self._need_plan()
        near_goal = self._goal_command(state, world)
        if near_goal is not None:
            return near_goal
        measured = state  # the command is the speed reached from the one measured now
        if self.cfg.delay_compensation:
            state, world = delayed(state, world)
        m = self.cfg.mppi
        ref = reference_trajectory(self.path, (state.x, state.y), m.speed, m.dt, m.horizon)
        sdf, origin = local_clearance(world.grid, (state.x, state.y), self.cfg.window_m)
        obs = world.obstacles.nearest((state.x, state.y), 8)
        poses = obs.predicted_poses(m.dt * np.arange(1, m.horizon + 1))
        sizes = np.array([[o.length, o.width] for o in obs.obstacles]).reshape(-1, 2)
        u, traj = self.ctl.command_arrays(state.as_array(), ref, sdf, origin, world.grid.resolution, poses, sizes,
                                          self._circles, self._radius)
        cmd = velocity_command(measured, u[0], u[1], m.dt, m.limits)
        return cmd, {"status": "ok", "predicted": traj, "reference": ref, "u": u}
