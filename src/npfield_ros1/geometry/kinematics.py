"""Differential-drive kinematics and limits of the Husky, shared by every controller.

State (x, y, theta, v) [m, m, rad, m/s], control (a, omega) [m/s^2, rad/s], held
constant over a step. With a and omega constant the unicycle has a closed-form
solution (Fresnel-free when omega = 0 is handled separately); :func:`rk4_step` is the
integrator that the optimisers mirror symbolically.
"""

import math
from dataclasses import dataclass

import numpy as np

from npfield_ros1.config import ConfigError

# Hardware limits of husky_velocity_controller (control.yaml of husky_control).
HUSKY_MAX_V = 1.0  # m/s
HUSKY_MAX_W = 2.0  # rad/s
HUSKY_MAX_A = 3.0  # m/s^2
HUSKY_MAX_ALPHA = 6.0  # rad/s^2


@dataclass
class DiffDriveLimits:
    """Planner limits (indoor defaults), never above the Husky controller's."""

    v_min: float = 0.0  # m/s; negative only when reversing is enabled
    v_max: float = 0.5  # m/s, indoor walking pace near people
    a_max: float = 0.5  # m/s^2, gentle on a loaded Husky
    w_max: float = 1.0  # rad/s
    allow_reverse: bool = False  # v_min < 0 needs this: the rear has no sensors

    def __post_init__(self):
        if not 0 < self.v_max <= HUSKY_MAX_V:
            raise ConfigError("limits.v_max must lie in (0, %.1f] m/s" % HUSKY_MAX_V)
        if self.v_min > self.v_max or self.v_min < -HUSKY_MAX_V:
            raise ConfigError("limits.v_min must lie in [-%.1f, v_max]" % HUSKY_MAX_V)
        if self.v_min < 0 and not self.allow_reverse:
            raise ConfigError("limits.v_min < 0 needs limits.allow_reverse: true")
        if not 0 < self.a_max <= HUSKY_MAX_A:
            raise ConfigError("limits.a_max must lie in (0, %.1f] m/s^2" % HUSKY_MAX_A)
        if not 0 < self.w_max <= HUSKY_MAX_W:
            raise ConfigError("limits.w_max must lie in (0, %.1f] rad/s" % HUSKY_MAX_W)


def unicycle_rhs(state: np.ndarray, u: np.ndarray) -> np.ndarray:
    """d/dt of (..., 4) states under (..., 2) controls."""
    x, y, th, v = np.moveaxis(state, -1, 0)
    a, w = np.moveaxis(u, -1, 0)
    return np.stack([v * np.cos(th), v * np.sin(th), w, a], axis=-1)


def rk4_step(state, u, dt: float, substeps: int = 4) -> np.ndarray:
    """Integrate (..., 4) states over ``dt`` with RK4 on ``substeps`` sub-intervals."""
    s = np.asarray(state, dtype=np.float64)
    u = np.asarray(u, dtype=np.float64)
    h = dt / substeps
    if s.shape == (4,) and u.shape == (2,):
        return np.array(_rk4_one(float(s[0]), float(s[1]), float(s[2]), float(s[3]), float(u[0]), float(u[1]), h,
                                 substeps))
    for _ in range(substeps):
        k1 = unicycle_rhs(s, u)
        k2 = unicycle_rhs(s + 0.5 * h * k1, u)
        k3 = unicycle_rhs(s + 0.5 * h * k2, u)
        k4 = unicycle_rhs(s + h * k3, u)
        s = s + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return s


def _rk4_one(x, y, th, v, a, w, h, substeps):
    """:func:`rk4_step` for one state in plain floats: the fallbacks' rollouts integrate one
    state a few hundred times per candidate, where numpy's per-call overhead is most of
    the cost (about 15x slower)."""
    for _ in range(substeps):
        # k = (v cos th, v sin th, w, a) at the four RK4 points; w and a are constant.
        v2, th2 = v + 0.5 * h * a, th + 0.5 * h * w
        th4, v4 = th + h * w, v + h * a
        c1, s1 = v * math.cos(th), v * math.sin(th)
        c2, s2 = v2 * math.cos(th2), v2 * math.sin(th2)
        # k3 is evaluated at the same heading and speed as k2 (they depend only on th, v).
        c4, s4 = v4 * math.cos(th4), v4 * math.sin(th4)
        x += h / 6.0 * (c1 + 4.0 * c2 + c4)
        y += h / 6.0 * (s1 + 4.0 * s2 + s4)
        th, v = th4, v4
    return x, y, th, v


def exact_step(state, u, dt: float) -> np.ndarray:
    """Closed-form solution for constant (a, omega) when a = 0, else fine RK4.

    The analytic reference of the integrators in the tests, and the arc a base drives on
    at its current speed while a delayed command is on its way (planners.local_common).
    """
    x, y, th, v = [float(c) for c in state]
    a, w = float(u[0]), float(u[1])
    if abs(a) > 0:
        return rk4_step(state, u, dt, substeps=64)
    if abs(w) < 1e-12:
        return np.array([x + v * dt * math.cos(th), y + v * dt * math.sin(th), th, v])
    th1 = th + w * dt
    return np.array([x + v / w * (math.sin(th1) - math.sin(th)), y - v / w * (math.cos(th1) - math.cos(th)), th1, v])
