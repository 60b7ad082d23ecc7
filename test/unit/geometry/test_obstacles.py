"""A moving obstacle moved on in time and carried into another frame."""

import math

import numpy as np

from npfield_ros1.geometry import MovingObstacle


def test_moved_on_moves_at_the_velocity_and_ages_only_a_coasting_track():
    measured = MovingObstacle(1.0, 2.0, 0.3, vx=1.0, vy=-0.5, id=4)
    on = measured.moved_on(0.4)
    assert (on.x, on.y, on.theta, on.id, on.unseen) == (1.4, 1.8, 0.3, 4, 0.0)
    coasting = MovingObstacle(1.0, 2.0, 0.3, vx=1.0, unseen=0.5).moved_on(0.25)
    assert coasting.unseen == 0.75 and coasting.x == 1.25
    assert measured.x == 1.0  # a copy: the track itself is not moved


def test_transformed_rotates_position_heading_and_velocity():
    o = MovingObstacle(1.0, 0.0, 0.0, vx=1.0, vy=0.0, length=0.9, width=0.4, id=7, unseen=0.3)
    g = o.transformed((2.0, 1.0, math.pi / 2))  # that frame sits at (2, 1), turned a quarter left
    np.testing.assert_allclose([g.x, g.y, g.theta, g.vx, g.vy], [2.0, 2.0, math.pi / 2, 0.0, 1.0], atol=1e-12)
    assert (g.length, g.width, g.id, g.unseen) == (0.9, 0.4, 7, 0.3)
    # The same walker in either frame is at the same place at every time.
    for t in (0.0, 1.5):
        x, y, _ = o.pose_at(t)
        c, s = math.cos(math.pi / 2), math.sin(math.pi / 2)
        np.testing.assert_allclose(g.pose_at(t)[:2], [2.0 + c * x - s * y, 1.0 + s * x + c * y], atol=1e-12)
