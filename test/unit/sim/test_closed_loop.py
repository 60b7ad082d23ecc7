"""The episode simulator: contacts between control instants, compute time that delays
commands, goal and time-out outcomes."""

import numpy as np
import pytest

from npfield_ros1.config import ConfigError
from npfield_ros1.geometry import MovingObstacle
from npfield_ros1.maps import GridMap
from npfield_ros1.planners.base import LocalPlanner, VelocityCommand
from npfield_ros1.sim.closed_loop import EpisodeConfig, simulate

FOLDED = [[-0.5, -0.33], [0.5, -0.33], [0.5, 0.33], [-0.5, 0.33]]


class ConstantCommand(LocalPlanner):
    """A test planner: always the same cmd_vel; optionally reports a compute time."""

    def __init__(self, v, w=0.0):
        self.v, self.w, self.calls = v, w, []

    def set_plan(self, path, goal_yaw=None):
        self.path = path

    def compute_velocity_commands(self, state, world):
        self.calls.append(world.t)
        self.delays = getattr(self, "delays", []) + [world.delay]
        return VelocityCommand(self.v, self.w), {"status": "ok"}

    def is_goal_reached(self, state):
        return False


class FakeClock:
    """perf_counter stand-in: each planner call seems to take ``cost`` seconds."""

    def __init__(self, cost):
        self.cost, self.now, self.n = cost, 0.0, 0

    def __call__(self):
        self.n += 1
        if self.n % 2 == 0:  # the second reading of a call
            self.now += self.cost
        return self.now


def _open(w=100, h=60):
    return GridMap(np.zeros((h, w), np.int8), 0.1)


def test_contact_between_control_instants_is_detected():
    # A 30 m/s box passes the standing robot between two 0.1 s control instants: at
    # t = 0 it is 1.15 m behind, at t = 0.1 it is 1.15 m past; only the 20 ms physics
    # steps see it.
    walker = MovingObstacle(3.0, 3.0, 0.0, 30.0, 0.0, 0.7, 0.5)
    cfg = EpisodeConfig(max_time=1.0, latency="ignore")
    r = simulate(ConstantCommand(0.0), _open(), (5.0, 3.0, 0.0), (9.0, 3.0), [walker], FOLDED,
                 np.array([[5.0, 3.0], [9.0, 3.0]]), cfg)
    assert r.collided and r.collision_with == "walker" and r.outcome == "collision"
    assert 0.0 < r.time < 0.1
    assert r.collision_speed == 0.0  # a standing robot hit: reported as such


def test_late_command_takes_effect_late():
    path = np.array([[1.0, 3.0], [9.0, 3.0]])

    def run(latency, cost):
        cfg = EpisodeConfig(max_time=1.0, latency=latency)
        p = ConstantCommand(0.5)
        r = simulate(p, _open(), (1.0, 3.0, 0.0), (9.0, 3.0), [], FOLDED, path, cfg, clock=FakeClock(cost))
        return r, p

    r_now, _ = run("ignore", 0.25)
    r_late, p_late = run("measured", 0.25)
    tr = r_late.trajectory
    # 0.25 s of compute: the first command acts at the physics step after t = 0.25 s, so
    # the robot still stands at the second call (0.26 s: the overrun delayed it too).
    assert np.allclose(tr[0, 1:3], [1.0, 3.0])
    assert np.isclose(p_late.calls[1], 0.26) and np.allclose(tr[1, 1:3], [1.0, 3.0])
    assert tr[2, 1] > 1.0
    # Without latency the base starts at once; after 1 s it is further along.
    assert r_now.trajectory[1, 1] > 1.0
    assert r_now.path_length > r_late.path_length + 0.1
    # Overrunning cycles: 0.26 s apart instead of 0.1 s.
    assert np.allclose(np.diff(p_late.calls), 0.26)


def test_fixed_delay_holds_every_command_that_long_whatever_the_compute_time():
    path = np.array([[1.0, 3.0], [9.0, 3.0]])
    cfg = EpisodeConfig(max_time=1.0, latency="0.05")
    p = ConstantCommand(0.5)
    r = simulate(p, _open(), (1.0, 3.0, 0.0), (9.0, 3.0), [], FOLDED, path, cfg, clock=FakeClock(0.25))
    # The 0.25 s compute time does not count: calls stay 0.1 s apart ...
    assert np.allclose(np.diff(p.calls), 0.1)
    # ... and the first command acts after 0.05 s, so the robot has moved by the second
    # call, but less than without any delay.
    r_now = simulate(ConstantCommand(0.5), _open(), (1.0, 3.0, 0.0), (9.0, 3.0), [], FOLDED, path,
                     EpisodeConfig(max_time=1.0, latency="ignore"))
    assert 1.0 < r.trajectory[1, 1] < r_now.trajectory[1, 1]


@pytest.mark.parametrize("latency, cost, told", [("ignore", 0.25, [0.0, 0.0]), ("0.05", 0.25, [0.06, 0.06]),
                                                 ("measured", 0.03, [0.0, 0.04])])
def test_the_planner_is_told_the_delay_its_command_will_have(latency, cost, told):
    # Fixed: that delay, rounded up to the physics step the command acts at (50 Hz);
    # measured: the last call's compute time so rounded (none before the first call).
    p = ConstantCommand(0.5)
    simulate(p, _open(), (1.0, 3.0, 0.0), (9.0, 3.0), [], FOLDED, np.array([[1.0, 3.0], [9.0, 3.0]]),
             EpisodeConfig(max_time=0.3, latency=latency), clock=FakeClock(cost))
    assert np.allclose(p.delays[:2], told)


@pytest.mark.parametrize("bad", ["sometimes", "-0.1", "2", "nan", ""])
def test_bad_latency_is_refused_by_name(bad):
    with pytest.raises(ConfigError, match="episode.latency"):
        EpisodeConfig(latency=bad)


def test_goal_needs_position_and_heading():
    path = np.array([[1.0, 3.0], [2.0, 3.0]])
    cfg = EpisodeConfig(max_time=10.0, latency="ignore", goal_xy_tolerance=0.2, goal_yaw_tolerance=0.3)
    r = simulate(ConstantCommand(0.3), _open(), (1.0, 3.0, 0.0), (2.0, 3.0, 0.0), [], FOLDED, path, cfg)
    assert r.success and r.outcome == "goal" and abs(r.trajectory[-1, 1] - 1.8) < 0.03
    # Facing the wrong way at the goal position: not reached; the robot drives on into the wall.
    cfg.max_time = 35.0
    r = simulate(ConstantCommand(0.3), _open(), (1.0, 3.0, 0.0), (2.0, 3.0, 3.1), [], FOLDED, path, cfg)
    assert not r.success and r.outcome == "collision" and r.collision_with == "map_edge"


def test_stuck_time_out_is_named():
    path = np.array([[1.0, 3.0], [5.0, 3.0]])
    r = simulate(ConstantCommand(0.0), _open(), (1.0, 3.0, 0.0), (5.0, 3.0), [], FOLDED, path,
                 EpisodeConfig(max_time=20.0, latency="ignore"))
    assert r.outcome == "timeout" and "stuck" in r.message and not r.collided


def test_a_walker_contact_says_whether_the_planner_knew_of_it_and_from_where():
    from npfield_ros1.sim.closed_loop import ConstantVelocity
    from npfield_ros1.sim.perception import TrackerPerception

    path = np.array([[5.0, 3.0], [9.0, 3.0]])
    cfg = EpisodeConfig(max_time=6.0, latency="ignore")
    # Walking up behind the standing robot, in the front laser's blind spot: never tracked.
    behind = MovingObstacle(1.0, 3.0, 0.0, 1.2, 0.0, 0.7, 0.5)
    r = simulate(ConstantCommand(0.0), _open(), (5.0, 3.0, 0.0), (9.0, 3.0), [behind], FOLDED, path, cfg,
                 TrackerPerception(_open(), [ConstantVelocity(behind)], np.random.default_rng(0)))
    assert r.collision_with == "walker" and r.collision_tracked is False
    assert abs(r.collision_bearing) > 170.0
    # Walking at it from ahead, in the laser's view: tracked when it hits.
    ahead = MovingObstacle(9.0, 3.0, np.pi, -1.2, 0.0, 0.7, 0.5)
    r = simulate(ConstantCommand(0.0), _open(), (5.0, 3.0, 0.0), (9.0, 3.0), [ahead], FOLDED, path, cfg,
                 TrackerPerception(_open(), [ConstantVelocity(ahead)], np.random.default_rng(0)))
    assert r.collision_with == "walker" and r.collision_tracked is True
    assert abs(r.collision_bearing) < 10.0
