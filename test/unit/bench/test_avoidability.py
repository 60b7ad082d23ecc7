"""Whether a walker contact could have been avoided from the walker's first sighting:
the manoeuvre family against the map and the walkers' true motion."""

import math

import numpy as np
import pytest

from npfield_ros1.bench.avoidability import (AvoidabilityConfig, contact_avoidable, escape_exists, manoeuvres,
                                             rollout)
from npfield_ros1.bench.errors import BenchError
from npfield_ros1.geometry import MovingObstacle
from npfield_ros1.maps import GridMap
from npfield_ros1.sim.closed_loop import ConstantVelocity, EpisodeConfig, simulate

FOLDED = [[-0.5, -0.33], [0.5, -0.33], [0.5, 0.33], [-0.5, 0.33]]


def _open(w=100, h=60):
    return GridMap(np.zeros((h, w), np.int8), 0.1)


def _corridor(width_cells=9, length=100):
    """A corridor along x, width_cells x 0.1 m wide, walls above and below."""
    g = np.full((width_cells + 2, length), 100, np.int8)
    g[1:-1, :] = 0
    return GridMap(g, 0.1)


def test_rollout_keeps_the_base_limits():
    cfg = AvoidabilityConfig()
    poses = rollout((0.0, 0.0, 0.0, 0.0, 0.0), 3.0, cfg)  # (M, T, 3)
    u1, h1, _, _ = manoeuvres(cfg)
    steps = poses.shape[1]
    assert poses.shape == (len(h1), int(math.ceil(3.0 / cfg.check_dt)), 3)
    speed = np.hypot(*np.moveaxis(np.diff(poses[:, :, :2], axis=1), 2, 0)) / cfg.check_dt
    assert speed.max() <= 1.0 + 1e-6  # the base's 1.0 m/s
    # Full speed ahead from standing: 3 m/s^2 ramps to 1.0 m/s in 1/3 s, so 3 s cover
    # 3.0 - 1/6 m; the hold of 5 s has not yet ended.
    i = int(np.nonzero((u1[:, 0] == 1.0) & (u1[:, 1] == 0.0) & (h1 == 5.0))[0][0])
    assert poses[i, steps - 1, 0] == pytest.approx(3.0 - 1.0 / 6.0, abs=0.03)
    assert abs(poses[i, :, 1]).max() < 1e-9


def test_a_crossing_walker_seen_early_is_avoidable():
    # 1.2 m/s across the robot's spot, 4 s away: stepping aside (or back) is easy.
    walker = ConstantVelocity(MovingObstacle(5.0, -2.0, math.pi / 2, 0.0, 1.2, 0.7, 0.5))
    assert escape_exists(_open(), FOLDED, (5.0, 3.0, 0.0, 0.0, 0.0), 0.0, 8.0, [walker])


def test_a_head_on_walker_in_a_corridor_is_not_unless_seen_far_enough():
    # A 0.9 m corridor, a walker at 1.4 m/s straight at the robot from 1.5 m: backing at the
    # base's 1.0 m/s only delays the contact, and there is no room to the side.
    grid = _corridor()
    walker = ConstantVelocity(MovingObstacle(6.5, 0.55, math.pi, -1.4, 0.0, 0.7, 0.5))
    assert not escape_exists(grid, FOLDED, (5.0, 0.55, 0.0, 0.0, 0.0), 0.0, 6.0, [walker])
    # Far enough away (the walker stands at the corridor's end after 5 s) backing out works.
    far = ConstantVelocity(MovingObstacle(9.5, 0.55, math.pi, -0.6, 0.0, 0.7, 0.5))
    assert escape_exists(grid, FOLDED, (3.0, 0.55, 0.0, 0.0, 0.0), 0.0, 3.0, [far])


def test_the_walls_count_a_step_aside_on_open_floor_is_refused_in_a_corridor():
    # The same head-on walker at 1.4 m/s from 2 m: on open floor the robot turns and steps
    # off its line; in a 0.9 m corridor there is no room to, and backing is too slow.
    def head_on(y):
        return ConstantVelocity(MovingObstacle(7.0, y, math.pi, -1.4, 0.0, 0.7, 0.5))

    assert escape_exists(_open(), FOLDED, (5.0, 3.0, 0.0, 0.0, 0.0), 0.0, 6.0, [head_on(3.0)])
    assert not escape_exists(_corridor(), FOLDED, (5.0, 0.55, 0.0, 0.0, 0.0), 0.0, 6.0, [head_on(0.55)])


def test_contact_avoidable_starts_at_the_first_sighting_and_needs_one():
    grid = _open()
    walker = ConstantVelocity(MovingObstacle(5.0, -2.0, math.pi / 2, 0.0, 1.2, 0.7, 0.5))
    traj = np.array([[0.0, 5.0, 3.0, 0.0, 0.0, 0.0], [4.0, 5.0, 3.0, 0.0, 0.0, 0.0]])
    assert contact_avoidable(grid, FOLDED, traj, [walker], math.nan, 4.2) is None
    assert contact_avoidable(grid, FOLDED, traj, [walker], 0.0, 4.2) is True
    with pytest.raises(BenchError, match="no trajectory row"):
        contact_avoidable(grid, FOLDED, traj, [walker], 9.0, 9.5)
    with pytest.raises(BenchError, match="must follow"):
        escape_exists(grid, FOLDED, (5.0, 3.0, 0.0, 0.0, 0.0), 2.0, 1.0, [walker])


def test_the_episode_records_when_a_walker_was_first_told_walking():
    from npfield_ros1.planners.base import LocalPlanner, VelocityCommand

    class Stand(LocalPlanner):
        def set_plan(self, path, goal_yaw=None):
            pass

        def compute_velocity_commands(self, state, world):
            return VelocityCommand(0.0, 0.0), {"status": "ok"}

        def is_goal_reached(self, state):
            return False

    ahead = MovingObstacle(9.0, 3.0, math.pi, -1.2, 0.0, 0.7, 0.5)
    r = simulate(Stand(), _open(), (5.0, 3.0, 0.0), (9.0, 3.0), [ahead], FOLDED, np.array([[5.0, 3.0], [9.0, 3.0]]),
                 EpisodeConfig(max_time=6.0, latency="ignore"))
    # True states: told from the first call; the contact when the 3.35 m gap has closed.
    assert r.collision_first_told == 0.0
    assert r.collision_time == pytest.approx((4.0 - 0.5 - 0.35) / 1.2, abs=0.03)
