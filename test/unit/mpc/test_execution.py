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
