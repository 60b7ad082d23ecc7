"""Tight passages driven segment by segment, turning in place on the vertices, and plans
that stand still before a drivable path (mpc/passages.py)."""

import math

import numpy as np

from npfield_ros1.geometry import MovingObstacle
from npfield_ros1.mpc import MPCConfig
from npfield_ros1.mpc.execution import BaseExecution
from npfield_ros1.mpc.passages import StallWatch, TightPassage
from npfield_ros1.mpc.safety import SafetyCheck
from npfield_ros1.planners import create_planner
from npfield_ros1.sim import run_episode

from helpers import FOLDED, doorway_room

CFG = MPCConfig()


# Up at a slant to a vertex below the door, square through it, on to the far side.
PATH = np.array([[6.0, 1.5], [4.0, 3.2], [4.0, 5.0], [2.0, 7.0]])


def _safety(grid, x0):
    s = SafetyCheck(FOLDED, CFG.dt, CFG.check_substeps, CFG.wall_margin, CFG.obstacle_margin, 5.0)
    s.prepare(grid, x0[:2])
    return s


def test_a_passage_is_tight_only_near_a_narrowdoorway_room():
    x0 = np.array([5.0, 2.35, 2.4, 0.3])  # 1.3 m before the vertex
    tp = TightPassage(CFG)
    stretch = tp.stretch(PATH, x0, _safety(doorway_room(0.8), x0))
    assert stretch is not None
    np.testing.assert_allclose(stretch[:3], PATH[:3])  # from the robot's segment through the door
    assert tp.stretch(PATH, x0, _safety(doorway_room(1.6), x0)) is None  # room to spare
    far = np.array([6.0, 1.5, 2.4, 0.0])
    short = TightPassage(MPCConfig(tight_reach=1.0))
    assert short.stretch(PATH, far, _safety(doorway_room(0.8), far)) is None  # the door beyond the reach
    assert TightPassage(MPCConfig(tight_room=0.0)).stretch(PATH, x0, _safety(doorway_room(0.8), x0)) is None


def test_the_plan_stops_on_the_vertex_and_turns_there_in_place():
    """Rolled out from 0.25 m/s, 0.3 m before the vertex: no stage passes the vertex by
    more than the arrival tolerance, the heading turns only once the base has stopped
    there, and the plan then drives along the next segment."""
    ex = BaseExecution(CFG.horizon, CFG.dt, CFG.limits)
    h_in = math.atan2(PATH[1, 1] - PATH[0, 1], PATH[1, 0] - PATH[0, 0])
    x0 = np.array([4.0 - 0.3 * math.cos(h_in), 3.2 - 0.3 * math.sin(h_in), h_in, 0.25])
    stretch = PATH[:3]
    U, k = TightPassage(CFG).plan(x0, stretch, ex, 0.25)
    X = ex.rollout(x0, U, k)
    along = (X[:, :2] - PATH[0]) @ (PATH[1] - PATH[0]) / np.hypot(*(PATH[1] - PATH[0]))
    before = X[:, 2] > h_in - 0.05  # still on the incoming heading
    assert along[before].max() <= np.hypot(*(PATH[1] - PATH[0])) + CFG.tight_arrive
    turning = ~before & (np.abs(X[:, 2] - math.pi / 2) > CFG.tight_align)
    assert turning.any() and np.all(np.hypot(X[turning, 0] - 4.0, X[turning, 1] - 3.2) < 2 * CFG.tight_arrive)
    assert np.all(np.abs(X[turning, 3]) < 0.02)
    assert X[-1, 1] > 3.3 and abs(X[-1, 0] - 4.0) < 0.02  # on through the door, on its line


def test_a_door_the_optimised_plan_cannot_line_up_with_is_driven_on_the_path():
    """An 0.8 m door (7 cm a side for the body) reached at a slant: the optimised plan
    alone (the stall watch off too) stops at the door, short of lining up with it; with the passage's plan the
    robot drives through without touching and reaches the goal."""
    grid = doorway_room(0.8)
    start, goal = (6.0, 1.5, 2.5), (2.0, 7.0)
    off = run_episode(create_planner("npfield_ros1/NPFieldDynamicMLP", {"mpc": {"tight_room": 0.0, "stall_time": 0.0}}),
                      grid, start, goal, [], FOLDED, max_time=40)
    assert not off.success and not off.collided
    on = run_episode(create_planner("npfield_ros1/NPFieldDynamicMLP", {}), grid, start, goal, [], FOLDED, max_time=40)
    assert on.success, on.message
    assert on.min_clearance_static > 0.01
    assert "ok:passage" in on.statuses


def _plan_states(x0, step):
    """(N+1, 4) states advancing ``step`` m per stage along +x from x0."""
    X = np.tile(np.asarray(x0, float), (CFG.horizon + 1, 1))
    X[:, 0] += step * np.arange(CFG.horizon + 1)
    return X


def test_the_stall_watch_follows_after_stall_time_of_standing_plans_for_stall_distance():
    path = np.array([[0.0, 0.0], [5.0, 0.0]])
    w = StallWatch(CFG)
    x0 = np.array([1.0, 0.0, 0.0, 0.0])
    assert not w.follow(x0, _plan_states(x0, 0.0), path, 10.0)
    assert not w.follow(x0, _plan_states(x0, 0.0), path, 10.0 + CFG.stall_time - 0.1)
    assert w.follow(x0, _plan_states(x0, 0.0), path, 10.0 + CFG.stall_time)
    moved = np.array([1.0 + CFG.stall_distance - 0.1, 0.0, 0.0, 0.2])  # following, whatever the plan does
    assert w.follow(moved, _plan_states(moved, 0.2), path, 20.0)
    done = np.array([1.0 + CFG.stall_distance + 0.05, 0.0, 0.0, 0.2])
    assert not w.follow(done, _plan_states(done, 0.2), path, 21.0)
    # A plan that moves, or one already at the goal, is no stall.
    w.reset()
    for t in (0.0, 5.0):
        assert not w.follow(x0, _plan_states(x0, 0.1), path, t)
    near_goal = np.array([4.7, 0.0, 0.0, 0.0])
    for t in (0.0, 5.0):
        assert not w.follow(near_goal, _plan_states(near_goal, 0.0), path, t)
    assert not StallWatch(MPCConfig(stall_time=0.0)).follow(x0, _plan_states(x0, 0.0), path, 0.0)


def test_a_plan_held_before_a_wide_door_by_a_standing_person_follows_the_path_through():
    """A 1.3 m door reached at a slant, a person standing 1.7 m beside it: next to a person
    the reference asks for a crawl, the walls at the door push back harder, and the
    optimised plan stops short of the door for good; after stall_time of that the path is
    followed through, clear of walls and person, to the goal."""
    grid = doorway_room(1.3)
    start, goal = (3.0, 1.5, 1.0), (4.0, 6.5)
    person = [MovingObstacle(5.6, 4.6, 0.0, 0.0, 0.0)]
    off = run_episode(create_planner("npfield_ros1/NPFieldDynamicMLP", {"mpc": {"stall_time": 0.0}}),
                      grid, start, goal, person, FOLDED, max_time=25)
    assert not off.success and not off.collided and off.trajectory[-1, 2] < 3.5  # short of the door
    on = run_episode(create_planner("npfield_ros1/NPFieldDynamicMLP", {}), grid, start, goal, person, FOLDED,
                     max_time=40)
    assert on.success and not on.collided, on.message
    assert "ok:follow" in on.statuses
