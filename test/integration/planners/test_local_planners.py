"""MPPI and CIAO* in closed loop: past a static wall, and around a crossing walker."""

import numpy as np
import pytest

from npfield_ros1.geometry import MovingObstacle
from npfield_ros1.maps import GridMap
from npfield_ros1.planners import create_planner
from npfield_ros1.sim import run_episode

from helpers import FOLDED

LOCAL = ["npfield_ros1/MPPI", "npfield_ros1/CIAOStar"]


@pytest.mark.parametrize("name", LOCAL)
def test_reaches_goal_past_static_wall(name):
    data = np.zeros((60, 70), np.int8)
    data[0:30, 33:37] = 100  # a wall up to y = 3.0 m between start and goal
    grid = GridMap(data, 0.1)
    r = run_episode(create_planner(name, {}), grid, (1.0, 1.0, 0.0), (6.0, 1.0), [], FOLDED, max_time=60)
    assert r.success, r.message
    assert r.min_clearance_static > 0  # the exact footprint never touched an occupied square
    assert r.trajectory[:, 2].max() > 3.0  # went over the wall's end


@pytest.mark.parametrize("name", LOCAL)
def test_keeps_clearance_from_crossing_obstacle(name):
    data = np.zeros((60, 80), np.int8)
    data[0, :] = data[-1, :] = 100
    grid = GridMap(data, 0.1)
    # A walker crosses the corridor where the robot will be after ~8 s.
    walker = MovingObstacle(4.0, 3.0 - 0.3 * 8.0, np.pi / 2, 0.0, 0.3)
    r = run_episode(create_planner(name, {}), grid, (1.0, 3.0, 0.0), (7.0, 3.0), [walker], FOLDED, max_time=60)
    assert r.success, r.message
    assert 0.0 < r.min_clearance_obstacles < 1.0  # kept clear of a walker that did come close
