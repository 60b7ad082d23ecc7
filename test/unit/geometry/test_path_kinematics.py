import math

import numpy as np
import pytest

from npfield_ros1.config import ConfigError
from npfield_ros1.geometry import MovingObstacle, ObstacleSet, polygon_distance, project, reference_trajectory, rectangle_polygon
from npfield_ros1.geometry.kinematics import DiffDriveLimits, exact_step, rk4_step


def test_rk4_matches_analytic_arc():
    s = np.array([1.0, 2.0, 0.3, 0.5])
    for w in (0.0, 0.7, -1.0):
        np.testing.assert_allclose(rk4_step(s, [0.0, w], 0.5, substeps=4), exact_step(s, [0.0, w], 0.5), atol=1e-7)
    # constant acceleration straight line: x = v t + a t^2 / 2
    out = rk4_step([0, 0, 0, 0.2], [0.4, 0.0], 1.0)
    assert out[0] == pytest.approx(0.2 + 0.2) and out[3] == pytest.approx(0.6)


def test_reference_resampled_from_projection():
    path = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 3.0]])
    assert project(path, (1.2, 0.5)) == pytest.approx(1.2)
    ref = reference_trajectory(path, (1.2, 0.5), 0.4, 0.5, 10)
    np.testing.assert_allclose(ref[:3, 0], [1.4, 1.6, 1.8])
    assert ref.shape == (10, 4) and (ref[:, 3] == 0.4).all()
    end = reference_trajectory(path, (4.0, 2.9), 0.4, 0.5, 3)
    np.testing.assert_allclose(end[:, :2], [[4.0, 3.0]] * 3)
    assert (end[:, 3] == 0).all() and end[0, 2] == pytest.approx(math.pi / 2)


def test_limits_validated():
    with pytest.raises(ConfigError, match="v_max"):
        DiffDriveLimits(v_max=1.5)
    with pytest.raises(ConfigError, match="allow_reverse"):
        DiffDriveLimits(v_min=-0.2)
    with pytest.raises(ConfigError, match="w_max"):
        DiffDriveLimits(w_max=2.5)


def test_moving_obstacle_queries():
    o = MovingObstacle(1.0, 1.0, 0.0, vx=0.5, vy=0.0, length=0.7, width=0.5)
    np.testing.assert_allclose(o.pose_at(2.0), [2.0, 1.0, 0.0])
    assert o.distance([[2.0, 2.0]], 2.0)[0] == pytest.approx(0.75)
    assert o.distance([[2.3, 1.1]], 2.0)[0] == 0.0
    s = ObstacleSet([o, MovingObstacle(5.0, 5.0, 0.0)])
    assert s.distance([[5.0, 5.5]], 0.0)[0] == pytest.approx(0.25)
    assert len(s.nearest((4.0, 4.0), 1)) == 1 and s.nearest((4.0, 4.0), 1).obstacles[0].x == 5.0
    assert ObstacleSet().distance([[0, 0]], 0.0)[0] == math.inf


def test_polygon_distance():
    a = rectangle_polygon(1.0, 1.0)
    assert polygon_distance(a, a + [2.0, 0.0]) == pytest.approx(1.0)
    assert polygon_distance(a, a + [0.5, 0.5]) == 0.0
    assert polygon_distance(a, 0.1 * a) == 0.0  # containment


def test_polygon_distances_batch_against_sampling():
    from npfield_ros1.geometry import points_in_polygon, transform_points
    from npfield_ros1.geometry.polygon import polygon_distances
    from helpers import ARM

    rng = np.random.default_rng(3)
    A, B = [], []
    for _ in range(200):
        A.append(transform_points(ARM, rng.uniform([-1, -1, -3], [1, 1, 3])))
        B.append(transform_points(rectangle_polygon(0.7, 0.5), rng.uniform([-2, -2, -3], [2, 2, 3])))
    d = polygon_distances(np.array(A), np.array(B))

    def boundary(p, n=400):  # dense samples of the outline
        q = np.roll(p, -1, axis=0)
        t = np.linspace(0, 1, n // len(p), endpoint=False)[:, None, None]
        return (p + t * (q - p)).reshape(-1, 2)

    for a, b, di in zip(A, B, d):
        ba, bb = boundary(a), boundary(b)
        overlap = points_in_polygon(ba, b).any() or points_in_polygon(bb, a).any()
        if overlap:
            assert di == 0.0
        else:
            brute = np.min(np.hypot(*(ba[:, None, :] - bb[None, :, :]).transpose(2, 0, 1)))
            assert di == pytest.approx(brute, abs=0.02)  # sampling step of the outlines
            assert di <= brute + 1e-12
