"""``npfield_ros1/NPFieldGPT``, ``.../NPFieldDynamicMLP``, ``.../NPFieldStaticMLP``: the
neural-potential MPC as local-planner plugins."""

from dataclasses import dataclass, field, replace

from npfield_ros1.config import ConfigError
from npfield_ros1.resources import models_dir

from npfield_ros1.planners.base import LocalPlanner, RobotState, World
from npfield_ros1.planners.goal import GoalApproach, GoalConfig
from npfield_ros1.planners.local_common import PathFollowerMixin, delayed, plugin_config, velocity_command


# What live tuning may change: the mpc: keys below, and limits: keys as limits_<name>.
# The horizon, step, solver and model stay: they shape the compiled problem.
TUNABLE_MPC = ("speed", "people_speed", "people_near", "people_far", "w_obstacle", "w_walker", "w_pos", "w_heading",
               "detour_offset", "wall_margin", "obstacle_margin", "walker_speed_margin", "unseen_growth",
               "evade_reverse_speed")
TUNABLE_LIMITS = ("v_max", "a_max", "w_max")


@dataclass
class NPFieldPlannerConfig:
    model: str = ""  # checkpoint; empty = the shipped models/<variant>.pt
    device: str = "cpu"
    threads: int = 1  # torch intra-op threads: a second thread gains little and loses much next to SLAM (README)
    footprint: list = field(default_factory=lambda: [[-0.5, -0.33], [0.5, -0.33], [0.5, 0.33], [-0.5, 0.33]])
    control_period: float = 0.1  # s between cycles: cmd_vel is the speed reached after it
    delay_compensation: bool = True  # plan from the state the command meets (World.delay on), not the measured one
    mpc: "object" = None  # MPCConfig
    goal: GoalConfig = field(default_factory=GoalConfig)


class NPFieldPlanner(PathFollowerMixin, LocalPlanner):
    variant = None

    def __init__(self, cfg: NPFieldPlannerConfig):
        from npfield_ros1.models.inference import NeuralPotential
        from npfield_ros1.mpc import NPFieldMPC

        self.cfg = cfg
        path = cfg.model or str(models_dir() / ("%s.pt" % self.variant))
        pot = NeuralPotential.load(path, cfg.device, cfg.threads, cfg.mpc.max_obstacles, variant=self.variant)
        self.mpc = NPFieldMPC(cfg.mpc, pot, cfg.footprint)
        self.goal = GoalApproach(cfg.goal, self.mpc.footprint, cfg.mpc.limits, cfg.control_period)

    @classmethod
    def from_config(cls, config, **_):
        from npfield_ros1.mpc import MPCConfig

        return cls(plugin_config(config, NPFieldPlannerConfig, "mpc", MPCConfig, "npfield_planner"))

    def on_new_plan(self):
        self.mpc.reset()

    def tunable(self) -> dict:
        """The running values of what ``reconfigure`` may change."""
        c = self.cfg.mpc
        out = {k: float(getattr(c, k)) for k in TUNABLE_MPC}
        out.update({"limits_" + k: float(getattr(c.limits, k)) for k in TUNABLE_LIMITS})
        return out

    def check_tuning(self, values: dict):
        """The MPC config that tunable ``values`` (names as ``tunable``) would give,
        validated as the YAML is; raises ConfigError."""
        unknown = sorted(set(values) - set(self.tunable()))
        if unknown:
            raise ConfigError("reconfigure: not tunable: %s" % ", ".join(unknown))
        lim = {k[len("limits_"):]: float(v) for k, v in values.items() if k.startswith("limits_")}
        rest = {k: float(v) for k, v in values.items() if not k.startswith("limits_")}
        try:
            limits = replace(self.cfg.mpc.limits, **lim)
            mpc_cfg = replace(self.cfg.mpc, limits=limits, **rest)
        except (ConfigError, ValueError, TypeError) as exc:
            raise ConfigError("reconfigure: %s" % exc) from None
        if mpc_cfg.speed > limits.v_max:
            raise ConfigError("reconfigure: speed %.2f above limits_v_max %.2f" % (mpc_cfg.speed, limits.v_max))
        return mpc_cfg

    def reconfigure(self, values: dict) -> dict:
        """Apply tunable values (``check_tuning``); the controller is rebuilt around the
        same model and keeps its plan. Changes nothing on a bad set (ConfigError).
        Returns the running values."""
        from npfield_ros1.mpc import NPFieldMPC

        mpc_cfg = self.check_tuning(values)
        limits = mpc_cfg.limits
        old = self.mpc
        mpc = NPFieldMPC(mpc_cfg, old.pot, self.cfg.footprint)
        mpc.plan, mpc.prev_X, mpc.detour = old.plan, old.prev_X, old.detour
        self.goal = GoalApproach(self.cfg.goal, mpc.footprint, limits, self.cfg.control_period)
        self.mpc, self.cfg = mpc, replace(self.cfg, mpc=mpc_cfg)
        return self.tunable()

    def compute_velocity_commands(self, state: RobotState, world: World):
        self._need_plan()
        near_goal = self._goal_command(state, world)
        if near_goal is not None:
            return near_goal
        if self.cfg.delay_compensation:
            state_at, world = delayed(state, world)  # the command's v is still the speed reached after a period
        else:
            state_at = state
        u, X, info = self.mpc.step(state_at.as_array(), self.path, world.grid, world.obstacles, world.t,
                                   yaw_rate=state_at.w)
        # An escape executes within its own (the base's) limits, a plan within the planner's.
        cmd = velocity_command(state, u[0], u[1], self.cfg.control_period, info.get("limits") or self.cfg.mpc.limits)
        if info.get("v_bounds") is not None:
            cmd.v = min(max(cmd.v, info["v_bounds"][0]), info["v_bounds"][1])
        info["predicted"] = X[1:]
        return cmd, info


    def potential_view(self, step: int, stride: int = 2):
        """The model's predicted potential over the last cycle's window at horizon step
        ``step`` (1..H) for the robot's heading, every ``stride``-th cell: (values (S', S'),
        origin (x, y), cell size); None before the first cycle. It evaluates (S / stride)^2
        poses (625 at the default stride; README: the GPT's time for them), so call it at a
        viewer's rate."""
        import numpy as np

        view = self.mpc.last_view
        if view is None:
            return None
        ctx, window, heading = view
        res = window.size_m / window.grid.shape[0] * max(1, int(stride))
        n = int(round(window.size_m / res))
        c = (np.arange(n) + 0.5) * res
        gx, gy = np.meshgrid(c, c)
        poses = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, heading)])
        k = min(max(int(step), 1), ctx.horizon) - 1
        values = ctx.potential(poses, jacobian=False)[:, k].reshape(n, n)  # (S', S'), row = y
        return values, (float(window.origin[0]), float(window.origin[1])), res


class NPFieldGPT(NPFieldPlanner):
    variant = "gpt"


class NPFieldDynamicMLP(NPFieldPlanner):
    variant = "dynamic_mlp"


class NPFieldStaticMLP(NPFieldPlanner):
    variant = "static_mlp"
