"""The global path checked and re-planned for the whole footprint (planners/footprint_path.py)."""

import math
import time

import numpy as np
import pytest

from npfield_ros1.config import ConfigError
from npfield_ros1.maps import GridMap
from npfield_ros1.planners import create_planner
from npfield_ros1.planners.footprint_path import FootprintPathConfig
from npfield_ros1.potential import FootprintChecker

from helpers import doorway_room

HUSKY = [[-0.5, -0.33], [0.5, -0.33], [0.5, 0.33], [-0.5, 0.33]]


def _planner(**cfg):
    return create_planner("npfield_ros1/ThetaStar", cfg)


def _drivable(grid, path, start_yaw, margin=0.0):
    """Independent of the planner's own check: the footprint every 2 cm along each segment
    at its heading and every 0.02 rad of the in-place turn at each vertex (and onto the
    first segment from the start heading) keeps ``margin`` from every cell square."""
    checker = FootprintChecker(np.array(HUSKY))
    poses, h = [], start_yaw
    for a, b in zip(path[:-1], path[1:]):
        hb = math.atan2(b[1] - a[1], b[0] - a[0])
        d = (hb - h + math.pi) % (2 * math.pi) - math.pi
        for t in np.linspace(0.0, 1.0, int(abs(d) / 0.02) + 2):
            poses.append((a[0], a[1], h + t * d))
        n = int(np.hypot(*(b - a)) / 0.02) + 2
        for t in np.linspace(0.0, 1.0, n):
            poses.append((a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), hb))
        h = hb
    return bool(checker.clear(grid, np.array(poses), margin).all())


START, GOAL = (1.5, 1.0, 0.0), (6.5, 7.0)  # diagonal to the doorway: the circle's path crosses it at a slant


def test_a_slanted_doorway_crossing_is_replanned_for_the_body():
    """Through a 0.9 m doorway the 0.66 m circle can cross at a slant, the 1.0 m long body
    cannot: the footprint-aware plan drives through it (checked here independently)."""
    grid = doorway_room(0.9)
    plain = _planner(footprint_path={"enabled": False}).make_plan(grid, START, GOAL)
    assert plain.success and not _drivable(grid, plain.path, START[2])  # the circle's path is not drivable
    res = _planner().make_plan(grid, START, GOAL)
    assert res.success and "footprint re-plan" in res.message
    assert _drivable(grid, res.path, START[2], margin=0.02)
    np.testing.assert_allclose(res.path[0], START[:2])
    np.testing.assert_allclose(res.path[-1], GOAL)
    # It crosses the wall line near perpendicular: a few long segments, not the lattice's steps.
    assert len(res.path) <= 8
    assert res.cost < 1.3 * plain.cost


def test_a_door_centred_between_two_cells_is_found_on_finer_cells():
    """A 0.8 m doorway from x = 3.6 to 4.4 m: the body with its margins needs 0.72 m, so
    its centre must lie within 4 cm of x = 4.0, a cell edge; the map's cell centres (3.95,
    4.05) are 5 cm off. The search on the map's cells finds no path; the finer cells do,
    and it is drivable."""
    grid = doorway_room(0.8)
    coarse = _planner(footprint_path={"refine": 1}).make_plan(grid, START, GOAL)
    assert not coarse.success and "no footprint-feasible path" in coarse.message
    res = _planner().make_plan(grid, START, GOAL)
    assert res.success and "footprint re-plan" in res.message
    assert _drivable(grid, res.path, START[2], margin=0.02)


def test_a_drivable_circle_path_is_kept():
    """Where the body can drive the circle's path (a 1.6 m doorway), it is returned as is."""
    grid = doorway_room(1.6)
    plain = _planner(footprint_path={"enabled": False}).make_plan(grid, START, GOAL)
    res = _planner().make_plan(grid, START, GOAL)
    assert res.success and "re-plan" not in res.message
    np.testing.assert_allclose(res.path, plain.path)


def test_no_footprint_feasible_path_is_reported_early():
    """A 0.7 m doorway: the 0.66 m circle fits (Theta* alone plans through it), the body
    with its margin does not, and there is no other way: a failed plan that says why,
    well before a controller would time out (timed after a first re-plan has compiled the
    search and made the kernels, once per process)."""
    _planner().make_plan(doorway_room(0.9), START, GOAL)
    grid = doorway_room(0.7)
    assert _planner(footprint_path={"enabled": False}).make_plan(grid, START, GOAL).success
    t0 = time.perf_counter()
    res = _planner().make_plan(grid, START, GOAL)
    assert time.perf_counter() - t0 < 1.5
    assert not res.success and res.path is None
    assert "no footprint-feasible path" in res.message


def test_a_turn_the_body_cannot_make_in_a_corridor_end():
    """A 1.0 m corridor ending in a wall with the exit to the side: the body can drive in
    but cannot turn where the corridor meets the exit; the planner says so."""
    data = np.full((60, 60), 100, np.int8)
    data[10:50, 25:35] = 0  # corridor 1.0 m wide, x in [2.5, 3.5], y in [1, 5]
    data[42:50, 35:55] = 0  # exit to the right at its top, 0.8 m high
    grid = GridMap(data, 0.1)
    circle = _planner(footprint_path={"enabled": False}).make_plan(grid, (3.0, 1.6, math.pi / 2), (5.0, 4.6))
    assert circle.success  # 0.66 m fits everywhere
    res = _planner().make_plan(grid, (3.0, 1.6, math.pi / 2), (5.0, 4.6))
    assert not res.success and "no footprint-feasible path" in res.message


def test_footprint_path_config_is_validated():
    with pytest.raises(ConfigError, match="margin"):
        FootprintPathConfig(margin=-0.1)
    with pytest.raises(ConfigError, match="footprint_path.footprint"):
        FootprintPathConfig(footprint=[[0, 0], [1, 0]])
    with pytest.raises(ConfigError, match="unknown field"):
        _planner(footprint_path={"margn": 0.1})
    with pytest.raises(ConfigError, match="refine"):
        FootprintPathConfig(refine=0)


def test_a_robot_trapped_by_its_own_pose_still_gets_the_route():
    """Nose-in 5 cm from a block it can neither turn beside nor drive through: no
    (cell, heading) path starts from its heading, but the route from its cell exists, so
    the plan succeeds (backing out is the local planner's job), not "no path"."""
    from npfield_ros1.planners.footprint_path import FootprintPath

    data = np.zeros((60, 60), np.int8)
    data[25:35, 36:38] = 100  # x in [3.6, 3.8], y in [2.5, 3.5]
    grid = GridMap(data, 0.1)
    start, goal = (3.05, 3.05, 0.0), (1.05, 3.05)
    fp = FootprintPath(FootprintPathConfig())
    cost = np.zeros(grid.shape)
    assert len(fp.search(grid, cost, (30, 30), 0.0, (30, 10))[0]) == 0  # the premise: trapped at heading 0
    res = _planner().make_plan(grid, start, goal)
    assert res.success, res.message
    np.testing.assert_allclose(res.path[0], start[:2])
