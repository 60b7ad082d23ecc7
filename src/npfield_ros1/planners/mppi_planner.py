"""``npfield_ros1/MPPI``: the MPPI baseline as a local-planner plugin."""

from dataclasses import dataclass, field

import numpy as np

from npfield_ros1.config import from_dict
from npfield_ros1.geometry import covering_circles, reference_trajectory
from npfield_ros1.geometry.polygon import validate_polygon
from npfield_ros1.planners.base import LocalPlanner, RobotState, World
from npfield_ros1.planners.local_common import GoalConfig, PathFollowerMixin, local_clearance, velocity_command


@dataclass
class MPPIPlannerConfig:
    mppi: "object" = None  # MPPIConfig, filled in from_config (keeps torch out of config parsing)
    footprint: list = field(default_factory=lambda: [[-0.5, -0.33], [0.5, -0.33], [0.5, 0.33], [-0.5, 0.33]])
    circles: int = 3  # covering circles of the footprint
    window_m: float = 6.0  # half-size of the local map crop: covers the 5 s horizon at 0.5 m/s
    goal: GoalConfig = field(default_factory=GoalConfig)


class MPPIPlanner(PathFollowerMixin, LocalPlanner):
    def __init__(self, cfg: MPPIPlannerConfig):
        import torch

        from npfield_ros1.mppi import MPPIController

        self.cfg = cfg
        self.goal_cfg = cfg.goal
        self.ctl = MPPIController(cfg.mppi)
        centres, r = covering_circles(validate_polygon(cfg.footprint, "mppi.footprint"), cfg.circles)
        self._circles = torch.tensor(centres, dtype=torch.float32)
        self._radius = r
        self._torch = torch

    @classmethod
    def from_config(cls, config, **_):
        from npfield_ros1.mppi import MPPIConfig

        if isinstance(config, MPPIPlannerConfig):
            return cls(config)
        config = dict(config)
        mppi = from_dict(MPPIConfig, config.pop("mppi", {}) or {}, "mppi")
        cfg = from_dict(MPPIPlannerConfig, config, "mppi_planner")
        cfg.mppi = mppi
        return cls(cfg)

    def on_new_plan(self):
        self.ctl.reset()

    def compute_velocity_commands(self, state: RobotState, world: World):
        self._need_plan()
        torch = self._torch
        m = self.cfg.mppi
        ref = reference_trajectory(self.path, (state.x, state.y), m.speed, m.dt, m.horizon)
        sdf, origin = local_clearance(world.grid, (state.x, state.y), self.cfg.window_m)
        times = world.t + m.dt * np.arange(1, m.horizon + 1)
        obs = world.obstacles.nearest((state.x, state.y), 8)
        poses = obs.predicted_poses(times - world.t)
        sizes = np.array([[o.length, o.width] for o in obs.obstacles]).reshape(-1, 2)
        from npfield_ros1.mppi import MPPIScene

        scene = MPPIScene(
            ref=torch.tensor(ref, dtype=torch.float32), sdf_m=torch.tensor(sdf, dtype=torch.float32), origin=origin,
            resolution=world.grid.resolution, obstacles=torch.tensor(poses, dtype=torch.float32),
            obstacle_size=torch.tensor(sizes, dtype=torch.float32), circles=self._circles, radius=self._radius,
        )
        u, traj = self.ctl.command(state.as_array(), scene)
        cmd = velocity_command(state, u[0], u[1], m.dt, m.limits)
        return cmd, {"status": "ok", "predicted": traj, "reference": ref, "u": u}
