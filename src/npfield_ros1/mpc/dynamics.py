"""Symbolic discrete dynamics: RK4 of the unicycle with acceleration, as a casadi.Function.

Mirrors :func:`npfield_ros1.geometry.kinematics.rk4_step` (tested equal).
"""

import casadi as ca


def casadi_rk4(dt: float, substeps: int = 2) -> ca.Function:
    """F(x (4,), u (2,)) -> x_next (4,) over ``dt`` with ``substeps`` RK4 steps."""
    x = ca.SX.sym("x", 4)
    u = ca.SX.sym("u", 2)

    def rhs(s):
        return ca.vertcat(s[3] * ca.cos(s[2]), s[3] * ca.sin(s[2]), u[1], u[0])

    h = dt / substeps
    s = x
    for _ in range(substeps):
        k1 = rhs(s)
        k2 = rhs(s + 0.5 * h * k1)
        k3 = rhs(s + 0.5 * h * k2)
        k4 = rhs(s + h * k3)
        s = s + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("husky_rk4", [x, u], [s], ["x", "u"], ["x_next"])
