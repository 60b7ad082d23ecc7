"""CIAO* (Schoels et al., "CIAO*: MPC-based safe motion planning in predictable dynamic
environments"): each stage's footprint circles must lie in a convex free region (a ball)
grown around the warm-start trajectory, with slack; solved as a CasADi NLP (IPOPT).

The OCP is built once per configuration with the regions as parameters, so each control
cycle only updates parameters and warm-starts.
"""

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from npfield_ros1.config import ConfigError
from npfield_ros1.geometry.kinematics import DiffDriveLimits
from npfield_ros1.mpc.dynamics import casadi_rk4


@dataclass
class CIAOConfig:
    horizon: int = 15  # stages
    dt: float = 0.3  # s per stage: 4.5 s look-ahead
    speed: float = 0.4  # m/s desired along the path
    limits: DiffDriveLimits = field(default_factory=DiffDriveLimits)
    w_pos: float = 5.0  # tracking weight on position [1/m^2]
    w_heading: float = 0.5
    w_speed: float = 1.0
    w_a: float = 0.5  # control effort
    w_w: float = 0.2
    w_terminal: float = 10.0
    w_slack: float = 1e4  # region violation: effectively hard, but always feasible
    max_iter: int = 40  # IPOPT iterations per cycle (warm-started)

    def __post_init__(self):
        if self.horizon < 2 or not self.dt > 0:
            raise ConfigError("ciao: horizon >= 2 and dt > 0 required")


class CIAOSolver:
    """The parametric OCP: min tracking + effort + slack s.t. dynamics, limits, regions."""

    def __init__(self, cfg: CIAOConfig, circles: np.ndarray, radius: float):
        self.cfg, self.circles, self.radius = cfg, np.asarray(circles, float), float(radius)
        n, lim = cfg.horizon, cfg.limits
        f = casadi_rk4(cfg.dt)
        opti = ca.Opti()
        X = opti.variable(4, n + 1)
        U = opti.variable(2, n)
        S = opti.variable(n)  # slack per stage [m]
        x0 = opti.parameter(4)
        ref = opti.parameter(4, n)  # x, y, heading, speed for stages 1..n
        centre = opti.parameter(2, n)  # region ball per stage
        rad = opti.parameter(n)
        opti.subject_to(X[:, 0] == x0)
        cost = 0
        for k in range(n):
            opti.subject_to(X[:, k + 1] == f(X[:, k], U[:, k]))
            xk = X[:, k + 1]
            dp = xk[0:2] - ref[0:2, k]
            w_pos = cfg.w_pos * (cfg.w_terminal if k == n - 1 else 1.0)
            cost += w_pos * ca.sumsqr(dp) + cfg.w_heading * (1 - ca.cos(xk[2] - ref[2, k]))
            cost += cfg.w_speed * (xk[3] - ref[3, k]) ** 2 + cfg.w_a * U[0, k] ** 2 + cfg.w_w * U[1, k] ** 2
            cost += cfg.w_slack * S[k] ** 2 + cfg.w_slack * 0.1 * S[k]
            c, s = ca.cos(xk[2]), ca.sin(xk[2])
            for cx, cy in self.circles:
                px = xk[0] + c * cx - s * cy
                py = xk[1] + s * cx + c * cy
                opti.subject_to((px - centre[0, k]) ** 2 + (py - centre[1, k]) ** 2 <= (rad[k] - self.radius + S[k]) ** 2)
            opti.subject_to(rad[k] - self.radius + S[k] >= 0)
        opti.subject_to(opti.bounded(-lim.a_max, U[0, :], lim.a_max))
        opti.subject_to(opti.bounded(-lim.w_max, U[1, :], lim.w_max))
        opti.subject_to(opti.bounded(lim.v_min, X[3, :], lim.v_max))
        opti.subject_to(S >= 0)
        opti.minimize(cost)
        opti.solver("ipopt", {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
                              "ipopt.max_iter": cfg.max_iter, "ipopt.warm_start_init_point": "yes"})
        self.opti, self.X, self.U, self.S = opti, X, U, S
        self.p = {"x0": x0, "ref": ref, "centre": centre, "rad": rad}

    def solve(self, x0, ref, centres, radii, X_init, U_init):
        """Returns (X (4, n+1), U (2, n), slack (n,), success, iterations)."""
        o = self.opti
        o.set_value(self.p["x0"], x0)
        o.set_value(self.p["ref"], ref.T)
        o.set_value(self.p["centre"], centres.T)
        o.set_value(self.p["rad"], radii)
        o.set_initial(self.X, X_init)
        o.set_initial(self.U, U_init)
        o.set_initial(self.S, 0.0)
        try:
            sol = o.solve()
            ok = True
        except RuntimeError:
            sol = o.debug
            ok = False
        stats = o.stats()
        X, U, S = (np.array(sol.value(v)).reshape(v.shape) for v in (self.X, self.U, self.S))
        return X, U, S, ok and stats.get("success", False), int(stats.get("iter_count", -1))
