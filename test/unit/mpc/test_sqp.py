"""The Gauss-Newton SQP's QP step: bounds kept, dynamics kept, the same optimum from two
independent QP solvers, on random problems of the MPC's shape."""

import numpy as np
import pytest

from npfield_ros1.geometry.path import wrap_angle
from npfield_ros1.mpc import MPCConfig
from npfield_ros1.mpc.sqp import GaussNewtonSQP


def _problems(sqp, count, seed=0):
    """Random linearisation points: speeds inside and outside the limits, controls beyond
    them (a warm start from an escape), states off the rollout, walkers in the way."""
    c, n = sqp.cfg, sqp.cfg.horizon
    rng = np.random.default_rng(seed)
    for trial in range(count):
        x0 = np.array([1.0, 2.0, rng.uniform(-3, 3), rng.uniform(-0.3, 1.2)])
        U = np.column_stack([rng.uniform(-3, 3, n) * c.limits.a_max, rng.uniform(-1, 1, n) * c.limits.w_max])
        X = sqp.rollout(x0, U) + rng.normal(0, 0.01, (n + 1, 4)) * (trial % 2)
        ref = X[1:] + rng.normal(0, 0.3, (n, 4))
        vals, jac = rng.uniform(0, 1, n), rng.normal(0, 2, (n, 3))
        walkers = (X[None, 1:, :2] + rng.normal(0, 0.3, (1, n, 2)), np.array([0.5])) if trial % 3 == 0 else None
        yield x0, X, U, ref, vals, jac, walkers


def _objective(sqp, x0, X, U, ref, vals, jac, walkers, dU, dX):
    """The Gauss-Newton model the QP minimises, written in the states and controls."""
    c, n = sqp.cfg, sqp.cfg.horizon
    e = X[1:] - ref
    e[:, 2] = wrap_angle(e[:, 2])
    wt = sqp.weights()
    grad = np.zeros((n, 4))
    grad[:, :3] = jac
    Hx = 2 * c.w_obstacle * grad[:, :, None] * grad[:, None, :] / (4 * np.maximum(vals, 1e-6)[:, None, None])
    Hx[:, np.arange(4), np.arange(4)] += 2 * wt
    gx = 2 * wt * e + c.w_obstacle * grad
    if walkers is not None:
        pen, unit = sqp.walker_penetration(X, walkers)
        for k, m in zip(*np.nonzero(pen)):
            J = -np.sqrt(c.w_walker) * unit[k, m]
            Hx[k, :2, :2] += 2 * np.outer(J, J)
            gx[k, :2] += 2 * J * np.sqrt(c.w_walker) * pen[k, m]
    obj = 0.5 * np.einsum("ki,kij,kj->", dX, Hx, dX) + (gx * dX).sum()
    return obj + c.w_a * ((U[:, 0] + dU[:, 0]) ** 2).sum() + c.w_w * ((U[:, 1] + dU[:, 1]) ** 2).sum()


@pytest.mark.parametrize("other", ["qpoases"])
def test_qp_step_keeps_bounds_and_dynamics_and_agrees_with_another_solver(other):
    cfg = MPCConfig()
    sqp, ref_sqp = GaussNewtonSQP(cfg), GaussNewtonSQP(MPCConfig(qp_solver=other))
    lim, n = cfg.limits, cfg.horizon
    reach = lim.a_max * cfg.dt * np.arange(1, n + 1)
    solved = 0
    for x0, X, U, ref, vals, jac, walkers in _problems(sqp, 120):
        step, other_step = sqp.qp_step(x0, X, U, ref, vals, jac, walkers), ref_sqp.qp_step(x0, X, U, ref, vals, jac, walkers)
        assert (step is None) == (other_step is None)
        if step is None:  # infeasible linearisation (states off the rollout): both say so
            continue
        solved += 1
        dU, dX = step
        u = U + dU
        assert np.all(np.abs(u[:, 0]) <= lim.a_max + 1e-7) and np.all(np.abs(u[:, 1]) <= lim.w_max + 1e-7)
        v = X[1:, 3] + dX[:, 3]
        assert np.all(v >= np.minimum(lim.v_min, x0[3] + reach) - 1e-7)
        assert np.all(v <= np.maximum(lim.v_max, x0[3] - reach) + 1e-7)
        # dX is the linearised dynamics of dU (dx_0 = 0).
        fx, A, B = (np.array(m) for m in sqp.lin(X[:-1].T, U.T))
        dx = np.zeros(4)
        for k in range(n):
            dx = (A[:, 4 * k:4 * k + 4] @ dx if k else 0.0) + B[:, 2 * k:2 * k + 2] @ dU[k] + fx[:, k] - X[k + 1]
            np.testing.assert_allclose(dX[k], dx, atol=1e-9)
        np.testing.assert_allclose(dU, other_step[0], atol=1e-5)
        a, b = (_objective(sqp, x0, X, U, ref, vals, jac, walkers, *s) for s in (step, other_step))
        assert a <= b + 1e-6 * max(1.0, abs(b))
    assert solved >= 90
