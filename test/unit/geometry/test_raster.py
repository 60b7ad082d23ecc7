"""The obstacle rasteriser shared by the dataset generator and the inference API."""

import math

import numpy as np

from npfield_ros1.geometry import ObstacleConfig, obstacle_cells, obstacle_cells_batch, points_in_polygon, rectangle_polygon


def test_obstacle_cells_outside_window_is_empty():
    ob, res = ObstacleConfig(), 0.1
    rr, cc = obstacle_cells((-5.0, -5.0, 0.0), ob, res, (50, 50))
    assert len(rr) == 0


def test_obstacle_cells_batch_equals_per_pose():
    """The horizon's poses in one call (union bounding box, each pose limited to its own)
    give each pose's cells exactly, including poses partly or wholly outside the window."""
    ob, res = ObstacleConfig(), 0.1
    rng = np.random.default_rng(4)
    for _ in range(20):
        start = rng.uniform(-1.0, 6.0, 2)
        th = rng.uniform(-math.pi, math.pi)
        k = np.arange(11)[:, None]
        poses = np.column_stack([start + 0.3 * k * [math.cos(th), math.sin(th)], np.full(11, th)])
        kk, rr, cc = obstacle_cells_batch(poses, ob, res, (50, 50))
        for i, (x, y, t) in enumerate(poses):
            # Brute force over every cell of the window: no bounding boxes at all.
            r_all, c_all = np.mgrid[0:50, 0:50]
            dx, dy = (c_all + 0.5) * res - x, (r_all + 0.5) * res - y
            c, s = math.cos(t), math.sin(t)
            inside = points_in_polygon(np.stack([c * dx + s * dy, -s * dx + c * dy], -1),
                                       rectangle_polygon(ob.length, ob.width))
            want_r, want_c = np.nonzero(inside)
            np.testing.assert_array_equal(rr[kk == i], want_r)
            np.testing.assert_array_equal(cc[kk == i], want_c)
            got_r, got_c = obstacle_cells((x, y, t), ob, res, (50, 50))
            np.testing.assert_array_equal(got_r, want_r)
            np.testing.assert_array_equal(got_c, want_c)
    kk, rr, cc = obstacle_cells_batch([(-5.0, -5.0, 0.0), (2.5, 2.5, 0.3)], ob, res, (50, 50))
    assert set(kk.tolist()) == {1} and len(rr) > 10
