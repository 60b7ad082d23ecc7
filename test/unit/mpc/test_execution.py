"""How the base executes fallback plans (mpc/execution.py)."""

import numpy as np
import pytest

from npfield_ros1.mpc import MPCConfig
from npfield_ros1.mpc.execution import BaseExecution


def test_back_off_reverses_the_distance_and_stops():
    c = MPCConfig()
    ex = BaseExecution(c.horizon, c.dt, c.limits)
    x0 = np.array([1.0, 2.0, np.pi / 2, 0.0])
    U, n_plan = ex.back_off(x0, 0.3, 0.15)
    X = ex.rollout(x0, U, n_plan, 0.0, c.escape_limits())
    assert X[:, 3].min() == pytest.approx(-0.15)  # never faster than asked
    np.testing.assert_allclose(X[-1, :2], (1.0, 1.7), atol=0.02)  # straight back along the heading
    assert X[-1, 3] == pytest.approx(0.0) and np.allclose(X[:, 2], np.pi / 2)
    # Within the planner's own limits (no reverse) it would not back off at all: the
    # controller executes it within the escape's.
    assert ex.rollout(x0, U, n_plan)[:, 1].min() >= x0[1] - 1e-9


def test_follow_path_tracks_the_path_and_stands_to_turn_at_a_sharp_corner():
    """Pure pursuit along an L: on the first leg it drives along the path; where the
    point ahead lies more than 90 degrees off, it turns standing (no corner cut wider
    than the lookahead)."""
    c = MPCConfig()
    ex = BaseExecution(c.horizon, c.dt, c.limits)
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, -2.0]])
    x0 = np.array([0.0, 0.05, 0.0, 0.0])
    U, n_plan = ex.follow_path(x0, path, 0.4, 0.3)
    X = ex.rollout(x0, U, n_plan)
    assert np.abs(X[:6, 1]).max() <= 0.05 and X[5, 0] > 0.7  # along the first leg, 5 cm off at most
    assert np.abs(X[:, 0]).max() < 1.15  # round the corner, overshooting it by less than the lookahead
    x1 = np.array([1.0, 0.0, 0.0, 0.0])  # on the vertex, the next leg 90 degrees right
    X1 = ex.rollout(x1, *ex.follow_path(x1, path, 0.4, 0.3))
    assert np.hypot(X1[2, 0] - 1.0, X1[2, 1]) < 0.05  # turns (nearly) on the spot first
    assert X1[-1, 1] < -1.0 and abs(X1[-1, 0] - 1.0) < 0.1  # then drives down the second leg


def _shim_drive(x0, w0, U, seconds):
    """The pose the Husky shim's ramps reach executing ``U``'s stage-constant (a, omega)
    (the planner's command each 0.1 s: speed integrated, yaw rate as planned) at 50 Hz."""
    from npfield_ros1.husky import HuskyShim, HuskyShimConfig

    shim = HuskyShim(HuskyShimConfig())
    shim.out = (float(x0[3]), float(w0))
    x, y, th, v_cmd = (float(c) for c in x0)
    t, dt = 0.0, 0.02
    while t < seconds - 1e-9:
        if round(t / dt) % 5 == 0:  # a 10 Hz command
            a, w = U[min(int(t / 0.5 + 1e-9), len(U) - 1)]
            v_cmd += a * 0.1
            shim.on_command(v_cmd, w, t)
        v, w = shim.update(t + dt)
        x, y, th = x + v * dt * np.cos(th + 0.5 * w * dt), y + v * dt * np.sin(th + 0.5 * w * dt), th + w * dt
        t += dt
    return np.array([x, y, th])


def test_the_rollout_ramps_the_yaw_rate_as_the_base_does():
    """Stopping an in-place turn of 1 rad/s: the base's yaw rate falls at 6 rad/s^2, so it
    turns on by about 1 / (2 * 6) rad after the command; a rollout that stops the turn at
    once is that far off, at a body corner 0.6 m out 5 cm, more than the wall margin."""
    c = MPCConfig()
    assert c.base_yaw_accel == pytest.approx(6.0)  # husky_velocity_controller's angular.z limit
    ex = BaseExecution(c.horizon, c.dt, c.limits, c.base_yaw_accel)
    x0 = np.array([0.0, 0.0, 0.3, 0.0])
    U = np.zeros((c.horizon, 2))  # stand, yaw rate 0
    ramped = ex.rollout(x0, U, w0=1.0)
    instant = ex.rollout(x0, U)
    assert instant[-1, 2] == pytest.approx(0.3)
    assert ramped[-1, 2] - 0.3 == pytest.approx(1.0 / 12.0, abs=1e-3)
    assert ramped[-1, 2] == pytest.approx(_shim_drive(x0, 1.0, U, 5.0)[2], abs=0.015)
    # From a turn the other way onto a turn while driving: the same ramp, and the
    # pose follows the shim's within 2 cm (and 0.02 rad) over the horizon.
    x1 = np.array([0.0, 0.0, 0.0, 0.3])
    U1 = np.tile([0.0, 0.8], (c.horizon, 1))
    X1 = ex.rollout(x1, U1, w0=-0.8)
    np.testing.assert_allclose(X1[-1, :3], _shim_drive(x1, -0.8, U1, 5.0), atol=0.02)
    assert abs(ex.rollout(x1, U1)[-1, 2] - X1[-1, 2]) > 0.2  # (0.8 + 0.8)^2 / (2 * 6) rad short
    # Without a ramp (yaw_accel 0) the yaw rate is reached at once, w0 or not.
    flat = BaseExecution(c.horizon, c.dt, c.limits)
    np.testing.assert_allclose(flat.rollout(x0, U, w0=1.0), instant)
