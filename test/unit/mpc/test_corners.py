"""Tight corners taken by stopping and turning in place (mpc/corners.py)."""

import math

import numpy as np

from npfield_ros1.geometry import reference_trajectory
from npfield_ros1.maps import GridMap
from npfield_ros1.mpc import MPCConfig
from npfield_ros1.mpc.corners import CornerTurns
from npfield_ros1.mpc.safety import SafetyCheck

HUSKY = [[-0.5, -0.33], [0.5, -0.33], [0.5, 0.33], [-0.5, 0.33]]
CFG = MPCConfig()


def _corridor_corner(width):
    """A corridor ``width`` wide going up x = 3 m from y = 0, turning right into one along
    y = 5 m: the path's vertex at (3, 5)."""
    data = np.full((80, 80), 100, np.int8)
    h = int(round(width / 2 / 0.1))
    data[0:50 + h, 30 - h:30 + h] = 0
    data[50 - h:50 + h, 30 - h:80] = 0
    return GridMap(data, 0.1)


PATH = np.array([[3.0, 0.5], [3.0, 5.0], [7.5, 5.0]])


def _apply(grid, x0):
    safety = SafetyCheck(HUSKY, CFG.dt, CFG.check_substeps, CFG.wall_margin, CFG.obstacle_margin, 2.5)
    safety.prepare(grid, x0[:2])
    ref = reference_trajectory(PATH, x0[:2], CFG.speed, CFG.dt, CFG.horizon)
    return ref, CornerTurns(CFG).apply(ref, PATH, x0, safety)


def test_a_tight_corner_holds_the_reference_at_the_vertex_turning():
    """In a 1.4 m corridor the body can turn at the vertex but not round it: the stages
    that would pass it stay on it, speed 0, turning towards the next segment."""
    x0 = np.array([3.0, 4.2, math.pi / 2, 0.3])
    ref, out = _apply(_corridor_corner(1.4), x0)
    assert (ref[:, 1] > 5.0 - 1e-9).sum() + (ref[:, 0] > 3.0 + 1e-9).sum() > 0  # the plain one runs round it
    held = np.hypot(out[:, 0] - 3.0, out[:, 1] - 5.0) < 1e-9
    assert held.sum() >= 5 and not held[0]  # 0.8 m to go: the first stages still drive there
    assert np.all(out[held, 3] == 0.0)
    turn = out[held, 2]
    assert np.all(np.diff(turn) <= 1e-9) and turn[-1] < turn[0]  # turning right, towards heading 0
    np.testing.assert_allclose(out[~held], ref[~held])  # up to the vertex: unchanged


def test_a_roomy_corner_and_an_aligned_robot_keep_the_plain_reference():
    x0 = np.array([3.0, 4.2, math.pi / 2, 0.3])
    ref, out = _apply(_corridor_corner(3.0), x0)  # room to round it
    np.testing.assert_allclose(out, ref)
    x1 = np.array([3.0, 5.0, 0.1, 0.0])  # turned at the vertex already
    ref, out = _apply(_corridor_corner(1.4), x1)
    np.testing.assert_allclose(out, ref)
