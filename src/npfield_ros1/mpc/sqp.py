"""The Gauss-Newton SQP of the neural-potential MPC.

Problem: x = (x, y, theta, v), u = (a, omega), stages k = 1..N at time k*dt (the models'
horizon steps). Cost sum_k ||x_k - x_ref,k||^2_Wx + ||u_k||^2_Wu + w_o J_o(x_k, k), plus a
terminal weight. The potential enters as the residual sqrt(w_o J) so only first
derivatives of the network are needed (each model's exact Jacobian, models/inference.py).

Why the SQP loop is written here: CasADi's sqpmethod wants an exact or BFGS Hessian of an
expression graph; a Gauss-Newton Hessian of an external network is assembled explicitly
in a few lines, and the QP itself (condensed to the control deltas) is CasADi's ``conic``
(DAQP by default).

Stage poses outside the model's window are evaluated at the nearest window point with
zero gradient across the border.
"""

from dataclasses import dataclass

import casadi as ca
import numpy as np

from npfield_ros1.geometry.path import wrap_angle
from npfield_ros1.mpc.config import MPCConfig
from npfield_ros1.mpc.dynamics import casadi_rk4


# Options that keep each CasADi QP plugin from printing every solve.
QUIET = {"qrqp": {"print_iter": False, "print_header": False}, "qpoases": {"printLevel": "none"}}


@dataclass
class SQPResult:
    """One solve: the optimised plan and how it went."""

    U: np.ndarray  # (N, 2) controls (a, omega)
    X: np.ndarray  # (N+1, 4) states rolled out from x0
    potential: np.ndarray  # (N,) stage potentials J_k(x_k)
    iterations: int  # QP steps taken
    status: str  # ok, not_converged (converged mode) or solver_failed


class GaussNewtonSQP:
    """``solve(x0, ref, ctx, window, U)``: SQP iterations from the controls ``U``."""

    def __init__(self, cfg: MPCConfig):
        self.cfg = cfg
        n = cfg.horizon
        self.F = casadi_rk4(cfg.dt, 4)
        x, u = ca.SX.sym("x", 4), ca.SX.sym("u", 2)
        fx = self.F(x, u)
        self.lin = ca.Function("lin", [x, u], [fx, ca.jacobian(fx, x), ca.jacobian(fx, u)]).map(n)
        self.sim = self.F.mapaccum("sim", n)  # one call simulates all N stages
        # The QP in the control deltas alone (the linearised dynamics eliminated): 2N
        # variables and N speed rows instead of 6N variables and 4N equalities.
        self.qp = ca.conic("mpc_qp", cfg.qp_solver, {"h": ca.Sparsity.dense(2 * n, 2 * n), "a": ca.Sparsity.dense(n, 2 * n)},
                           QUIET.get(cfg.qp_solver, {}))

    def rollout(self, x0, U):
        """(N+1, 4) states from x0 under controls U (N, 2): the same RK4 as the QP's model."""
        xs = np.array(self.sim(np.asarray(x0, float), np.asarray(U, float).T))  # (4, N)
        return np.vstack([np.asarray(x0, float)[None], xs.T])

    def weights(self):
        c = self.cfg
        w = np.tile([c.w_pos, c.w_pos, c.w_heading, c.w_speed], (c.horizon, 1))
        w[-1] *= c.w_terminal
        return w  # (N, 4)

    def potential(self, ctx, X, window):
        """Stage potentials J_k(x_k) (N,) and gradients (N, 3) in the map frame."""
        local = window.to_local(X[1:, :3])
        lo, hi = 1e-6, window.size_m - 1e-6
        clamped = local.copy()
        clamped[:, :2] = np.clip(local[:, :2], lo, hi)
        vals, jac = ctx.stage_potential(clamped)
        jac = jac.copy()
        outside = (local[:, :2] < lo) | (local[:, :2] > hi)
        jac[:, :2][outside] = 0.0  # the clamp's derivative across the border
        return vals, jac

    @staticmethod
    def potential_values(ctx, X, window):
        """Stage potentials (N,) of a plan's states X (N+1, 4), without gradients: what a
        plan that was not optimised (a fallback) is reported with."""
        local = window.to_local(X[1:, :3])
        local[:, :2] = np.clip(local[:, :2], 1e-6, window.size_m - 1e-6)
        return ctx.stage_potential(local, jacobian=False)

    @staticmethod
    def walker_penetration(X, walkers):
        """(N, M) how far each stage's position is inside each walker's predicted disc [m]
        (0 outside), with the (N, M, 2) unit vectors from the walker to the robot."""
        Q, R = walkers  # (M, N, 2) predicted centres at the stage times, (M,) disc radii
        d = X[1:, None, :2] - np.transpose(Q, (1, 0, 2))  # (N, M, 2)
        dist = np.maximum(np.hypot(d[..., 0], d[..., 1]), 1e-6)
        return np.maximum(0.0, R[None, :] - dist), d / dist[..., None]

    def cost(self, X, U, ref, vals, walkers=None):
        c = self.cfg
        e = X[1:] - ref
        e[:, 2] = wrap_angle(e[:, 2])
        total = (self.weights() * e ** 2).sum() + c.w_a * (U[:, 0] ** 2).sum() + c.w_w * (U[:, 1] ** 2).sum() \
            + c.w_obstacle * vals.sum()
        if walkers is not None and len(walkers[1]):
            total += c.w_walker * (self.walker_penetration(X, walkers)[0] ** 2).sum()
        return float(total)

    def qp_step(self, x0, X, U, ref, vals, jac, walkers=None):
        """Solve the Gauss-Newton QP in the deltas; returns (dU (N, 2), dX (N, 4)) or None."""
        c, n = self.cfg, self.cfg.horizon
        fx, A, B = self.lin(X[:-1].T, U.T)
        fx, A, B = np.array(fx), np.array(A), np.array(B)  # (4, N), (4, 4N), (4, 2N)
        A = A.reshape(4, n, 4).transpose(1, 0, 2)  # (N, 4, 4): A_k = d f(x_k, u_k) / d x_k
        B = B.reshape(4, n, 2).transpose(1, 0, 2)  # (N, 4, 2)
        # Linearised dynamics dx_{k+1} = A_k dx_k + B_k du_k + (f(x_k, u_k) - x_{k+1}), dx_0 = 0,
        # as dx_{k+1} = S_k du + s_k: (N, 4, 2N) and (N, 4).
        S = np.zeros((n, 4, 2 * n))
        s = np.zeros((n, 4))
        res = fx.T - X[1:]
        S[0, :, 0:2], s[0] = B[0], res[0]
        for k in range(1, n):
            S[k] = A[k] @ S[k - 1]
            S[k, :, 2 * k:2 * k + 2] = B[k]
            s[k] = A[k] @ s[k - 1] + res[k]
        e = X[1:] - ref  # (N, 4)
        e[:, 2] = wrap_angle(e[:, 2])
        wt = self.weights()
        # Gauss-Newton on r = sqrt(w_o J): r r' = w_o J' J' / (4 J), r r_x = w_o J' / 2.
        grad = np.zeros((n, 4))
        grad[:, :3] = jac
        jk = np.maximum(vals, 1e-6)
        Hx = 2 * c.w_obstacle * grad[:, :, None] * grad[:, None, :] / (4 * jk[:, None, None])  # (N, 4, 4)
        Hx[:, np.arange(4), np.arange(4)] += 2 * wt + 1e-6
        gx = 2 * wt * e + c.w_obstacle * grad  # (N, 4)
        if walkers is not None and len(walkers[1]) and c.w_walker > 0:
            # Gauss-Newton on r = sqrt(w) (R - |p - q|) inside a walker's predicted disc:
            # the model may under-predict a fast walker, the prediction does not.
            pen, unit = self.walker_penetration(X, walkers)
            for k, m in zip(*np.nonzero(pen)):
                J = -np.sqrt(c.w_walker) * unit[k, m]  # (2,) d r / d (x, y)
                Hx[k, :2, :2] += 2 * np.outer(J, J)
                gx[k, :2] += 2 * J * np.sqrt(c.w_walker) * pen[k, m]
        HS = Hx @ S  # (N, 4, 2N)
        H = np.einsum("kia,kib->ab", S, HS)
        H[np.arange(0, 2 * n, 2), np.arange(0, 2 * n, 2)] += 2 * c.w_a + 1e-6
        H[np.arange(1, 2 * n, 2), np.arange(1, 2 * n, 2)] += 2 * c.w_w + 1e-6
        g = np.einsum("kia,ki->a", S, gx + np.einsum("kij,kj->ki", Hx, s))
        g[0::2] += 2 * c.w_a * U[:, 0]
        g[1::2] += 2 * c.w_w * U[:, 1]
        lim = c.limits
        lbx = np.ravel(np.column_stack([-lim.a_max - U[:, 0], -lim.w_max - U[:, 1]]))
        ubx = np.ravel(np.column_stack([lim.a_max - U[:, 0], lim.w_max - U[:, 1]]))
        # A base moving outside the limits (backing away from a walker) gets back inside
        # them at a_max: the speed bounds are what is reachable by each stage.
        reach = lim.a_max * c.dt * np.arange(1, n + 1)
        lba = np.minimum(lim.v_min, x0[3] + reach) - X[1:, 3] - s[:, 3]
        uba = np.maximum(lim.v_max, x0[3] - reach) - X[1:, 3] - s[:, 3]
        try:
            sol = self.qp(h=H, g=g, a=S[:, 3, :], lba=lba, uba=uba, lbx=lbx, ubx=ubx)
        except RuntimeError:
            return None
        if not self.qp.stats().get("success", False):
            return None
        du = np.array(sol["x"]).ravel()
        if not np.all(np.isfinite(du)):
            return None
        return du.reshape(n, 2), S @ du + s

    def solve(self, x0, ref, ctx, window, U, budget=None, walkers=None):
        """SQP from controls ``U``: an :class:`SQPResult`."""
        c = self.cfg
        X = self.rollout(x0, U)
        iters, status = 0, "ok"
        vals, jac = self.potential(ctx, X, window)
        if budget is None:
            budget = c.rti_iterations if c.mode == "rti" else c.max_iterations
        for it in range(budget):
            step = self.qp_step(x0, X, U, ref, vals, jac, walkers)
            if step is None:
                status = "solver_failed"
                break
            dU, dX = step
            iters += 1
            alpha = 1.0
            if c.mode == "converged":  # backtracking on the cost of the re-simulated trajectory
                cur = self.cost(X, U, ref, vals, walkers)
                while alpha > 1e-3:
                    Ut = U + alpha * dU
                    Xt = self.rollout(x0, Ut)
                    vt = self.potential_values(ctx, Xt, window)
                    if self.cost(Xt, Ut, ref, vt, walkers) <= cur:
                        break
                    alpha *= 0.5
            U = U + alpha * dU
            U[:, 0] = np.clip(U[:, 0], -c.limits.a_max, c.limits.a_max)
            U[:, 1] = np.clip(U[:, 1], -c.limits.w_max, c.limits.w_max)
            X = self.rollout(x0, U)
            reach = c.limits.a_max * c.dt * np.arange(len(X))
            X[:, 3] = np.clip(X[:, 3], np.minimum(c.limits.v_min, x0[3] + reach), np.maximum(c.limits.v_max, x0[3] - reach))
            if it == budget - 1:  # no QP follows: the values alone (a GPT's backward pass is a third of a cycle)
                vals = self.potential_values(ctx, X, window)
            else:
                vals, jac = self.potential(ctx, X, window)
            if np.linalg.norm(alpha * dU) < c.tol:
                break
        else:
            if c.mode == "converged" and budget > 0:
                status = "not_converged"
        return SQPResult(U, X, vals, iters, status)

    # -- the control cycle ------------------------------------------------------------------
