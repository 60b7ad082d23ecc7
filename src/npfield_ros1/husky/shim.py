"""Velocity shim: what reaches ``husky_velocity_controller/cmd_vel`` is always within the
controller's limits, falls to zero when commands stop, and stays zero while e-stopped.

Times are seconds on the caller's clock; speeds m/s and rad/s.
"""

import math
from dataclasses import dataclass

from npfield_ros1.config import ConfigError
from npfield_ros1.geometry.kinematics import HUSKY_MAX_A, HUSKY_MAX_ALPHA, HUSKY_MAX_V, HUSKY_MAX_W


@dataclass
class HuskyShimConfig:
    max_v: float = HUSKY_MAX_V  # m/s, husky_velocity_controller's linear.x.max_velocity
    max_w: float = HUSKY_MAX_W  # rad/s, angular.z.max_velocity
    max_a: float = HUSKY_MAX_A  # m/s^2, linear.x.max_acceleration
    max_alpha: float = HUSKY_MAX_ALPHA  # rad/s^2, angular.z.max_acceleration
    cmd_vel_timeout: float = 0.25  # s without a command before ramping to zero (the controller's own default)
    rate: float = 50.0  # Hz output rate: the controller's control loop

    def __post_init__(self):
        for name, hw in (("max_v", HUSKY_MAX_V), ("max_w", HUSKY_MAX_W), ("max_a", HUSKY_MAX_A),
                         ("max_alpha", HUSKY_MAX_ALPHA)):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0 < v <= hw):
                raise ConfigError("husky_shim.%s must lie in (0, %g], got %r" % (name, hw, v))
        if not self.cmd_vel_timeout > 0 or not self.rate > 0:
            raise ConfigError("husky_shim.cmd_vel_timeout and rate must be positive")


class HuskyShim:
    def __init__(self, cfg: HuskyShimConfig):
        self.cfg = cfg
        self.target = (0.0, 0.0)
        self.out = (0.0, 0.0)
        self.t_cmd = -math.inf
        self.t_last = None
        self.estop = False
        self.rejected = 0
        self.timed_out = True

    def on_command(self, v: float, w: float, t: float) -> bool:
        """A cmd_vel; non-finite commands are dropped (target zero) and counted."""
        if not (math.isfinite(v) and math.isfinite(w)):
            self.rejected += 1
            self.target = (0.0, 0.0)
            return False
        c = self.cfg
        self.target = (min(max(v, -c.max_v), c.max_v), min(max(w, -c.max_w), c.max_w))
        self.t_cmd = t
        return True

    def on_estop(self, active: bool) -> None:
        """True latches zero output until a False arrives."""
        self.estop = bool(active)
        if self.estop:
            self.target = (0.0, 0.0)
            self.out = (0.0, 0.0)

    def update(self, t: float):
        """Output (v, w) at time t, rate-limited towards the current target."""
        c = self.cfg
        dt = 1.0 / c.rate if self.t_last is None else max(0.0, t - self.t_last)
        self.t_last = t
        self.timed_out = t - self.t_cmd > c.cmd_vel_timeout
        if self.estop:
            self.out = (0.0, 0.0)  # an e-stop is not rate-limited: the base's brakes are
            return self.out
        tv, tw = (0.0, 0.0) if self.timed_out else self.target
        v, w = self.out
        v += min(max(tv - v, -c.max_a * dt), c.max_a * dt)
        w += min(max(tw - w, -c.max_alpha * dt), c.max_alpha * dt)
        self.out = (v, w)
        return self.out

    def status(self) -> dict:
        return {"estop": self.estop, "timed_out": self.timed_out, "rejected": self.rejected,
                "v": self.out[0], "w": self.out[1]}
