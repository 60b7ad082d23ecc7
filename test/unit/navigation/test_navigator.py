"""The navigation state machine on small grids, driven by a unicycle at the control rate."""

import math

import numpy as np
import pytest

from npfield_ros1.config import ConfigError
from npfield_ros1.maps import GridMap
from npfield_ros1.navigation import (ABORTED, CONTROLLING, IDLE, PLANNING, RECOVERING, SUCCEEDED, NavigationError,
                                     Navigator, NavigatorConfig, disc_free, footprint_free, goal_problem, overlay)
from npfield_ros1.navigation.plugins import create_planners, local_planner_config
from npfield_ros1.planners import create_planner
from npfield_ros1.planners.base import LocalPlanner, VelocityCommand

from helpers import FOLDED, REPO

PLANNERS_YAML = REPO / "config" / "planners.yaml"


def open_grid(w=80, h=60):
    data = np.zeros((h, w), np.int8)
    data[0, :] = data[-1, :] = data[:, 0] = data[:, -1] = 100  # walls round an open room
    return GridMap(data, 0.1)


def drive(nav, grid, pose, seconds, dt=0.1, on_step=None):
    """Run the navigator in closed loop with an ideal unicycle; returns (pose, states seen)."""
    x, y, th = pose
    v = w = 0.0
    seen = []
    for k in range(int(round(seconds / dt))):
        now = k * dt
        cmd, st = nav.step(now, (x, y, th), (v, w), grid, grid)
        seen.append(st.state)
        if on_step is not None:
            on_step(now, cmd, st)
        if st.state in (SUCCEEDED, ABORTED):
            break
        v, w = cmd.v, cmd.w
        x, y, th = x + v * dt * math.cos(th + 0.5 * w * dt), y + v * dt * math.sin(th + 0.5 * w * dt), th + w * dt
        th = math.atan2(math.sin(th), math.cos(th))
    return (x, y, th), seen


class FailingPlanner(LocalPlanner):
    """A local planner that never finds a valid command: what the recovery sequence is for."""

    def __init__(self):
        self.plans = 0

    def set_plan(self, path, goal_yaw=None):
        self.plans += 1

    def compute_velocity_commands(self, state, world):
        return VelocityCommand(0.0, 0.0), {"status": "solver_failed:braking", "ok": False}

    def is_goal_reached(self, state):
        return False


def theta_star():
    return create_planner("npfield_ros1/ThetaStar", {"robot_width": 0.66})


def mppi_navigator(**cfg):
    local_cfg = local_planner_config("npfield_ros1/MPPI", PLANNERS_YAML, 0.2, 0.1)
    local_cfg["mppi"].update(samples=200, threads=1)  # small and fast (one thread: CI shares the cores)
    l = create_planner("npfield_ros1/MPPI", local_cfg)
    assert (l.cfg.goal.xy_tolerance, getattr(l.cfg.goal, "yaw_tolerance", 0.1)) == (0.2, 0.1)
    return Navigator(NavigatorConfig(**cfg), theta_star(), l)


def test_goal_reached_on_open_grid():
    grid = open_grid()
    nav = mppi_navigator()
    nav.set_goal((5.5, 4.0, math.pi / 2), 0.0)
    pose, seen = drive(nav, grid, (1.5, 2.0, 0.0), 60.0)
    assert seen[-1] == SUCCEEDED, nav.message
    assert math.hypot(pose[0] - 5.5, pose[1] - 4.0) <= 0.2
    assert abs(math.atan2(math.sin(pose[2] - math.pi / 2), math.cos(pose[2] - math.pi / 2))) <= 0.1
    assert seen[0] == CONTROLLING  # planned in the first cycle


def test_goal_in_wall_is_aborted_with_reason():
    grid = open_grid()
    nav = Navigator(NavigatorConfig(), theta_star(), FailingPlanner())
    nav.set_goal((0.05, 3.0, 0.0), 0.0)  # the west wall's cell
    cmd, st = nav.step(0.0, (1.5, 3.0, 0.0), (0.0, 0.0), grid, grid)
    assert st.state == ABORTED and "occupied cell" in st.message
    assert (cmd.v, cmd.w) == (0.0, 0.0)
    nav.set_goal((20.0, 3.0, 0.0), 0.0)
    _, st = nav.step(0.0, (1.5, 3.0, 0.0), (0.0, 0.0), grid, grid)
    assert st.state == ABORTED and "outside the global costmap" in st.message


def test_unreachable_goal_aborted_after_patience():
    grid = open_grid()
    grid.data[:, 40] = 100  # a wall across the room: the east half cannot be reached
    nav = Navigator(NavigatorConfig(planner_patience=1.0, recovery_behaviors=["clear_costmaps"]), theta_star(),
                    FailingPlanner(), clear_costmaps=lambda: None)
    nav.set_goal((6.0, 3.0, 0.0), 0.0)
    _, seen = drive(nav, grid, (1.5, 3.0, 0.0), 10.0)
    assert seen[-1] == ABORTED
    assert "no plan within planner_patience" in nav.message and "unreachable" in nav.message
    assert RECOVERING in seen  # clear costmaps ran before giving up
    nav.set_goal((6.0, 3.0, 0.0), 0.0)
    nav.cfg.max_planning_retries = 0  # a single failed plan is enough
    nav.cfg.recovery_behavior_enabled = False
    _, st = nav.step(0.0, (1.5, 3.0, 0.0), (0.0, 0.0), grid, grid)
    assert st.state == ABORTED and "after" not in st.message


def test_recovery_sequence_when_local_planner_keeps_failing():
    grid = open_grid()
    cleared = []
    local = FailingPlanner()
    nav = Navigator(NavigatorConfig(controller_patience=0.5), theta_star(), local, clear_costmaps=lambda: cleared.append(1))
    nav.set_goal((6.0, 3.0, 0.0), 0.0)
    order, turning, backing = [], [], []

    def watch(now, cmd, st):
        if st.state == RECOVERING and (not order or order[-1] != nav.behavior.name):
            order.append(nav.behavior.name)
        if st.state == RECOVERING and cmd.w > 0:
            turning.append(cmd.w)
        if st.state == RECOVERING and cmd.v < 0:
            backing.append(cmd.v)

    _, seen = drive(nav, grid, (3.0, 3.0, 0.0), 60.0, on_step=watch)
    assert seen[-1] == ABORTED
    assert "no valid control within controller_patience" in nav.message and "after 3 recovery behaviours" in nav.message
    assert order == ["clear_costmaps", "rotate", "back_up"]
    assert cleared == [1] and turning and backing
    assert max(abs(v) for v in backing) <= 0.1
    assert local.plans == 4  # planned for the goal and again after each recovery


def test_rotate_skipped_near_a_wall_and_back_up_checked():
    grid = open_grid()
    nav = Navigator(NavigatorConfig(controller_patience=0.2, recovery_behaviors=["rotate", "back_up"]),
                    theta_star(), FailingPlanner())
    nav.set_goal((6.0, 3.0, 0.0), 0.0)
    cmds = []
    # The rear touching the west wall (x = 0.1 m), facing east: no room to turn (disc r = 0.6 m) nor to back up.
    _, seen = drive(nav, grid, (0.6, 3.0, 0.0), 30.0, on_step=lambda t, c, s: cmds.append((s.state, c.v, c.w)))
    assert seen[-1] == ABORTED
    assert all((v, w) == (0.0, 0.0) for s, v, w in cmds if s == RECOVERING)
    assert RECOVERING in seen and "after 2 recovery behaviours" in nav.message


def test_preemption_and_cancel_reset_state():
    grid = open_grid()
    local = FailingPlanner()
    nav = Navigator(NavigatorConfig(controller_patience=0.3), theta_star(), local)
    nav.set_goal((6.0, 3.0, 0.0), 0.0)
    _, seen = drive(nav, grid, (3.0, 3.0, 0.0), 1.0)
    assert nav.state == RECOVERING and nav.recovery_index >= 1
    nav.set_goal((5.0, 4.0, 0.0), 1.0)  # preempts: fresh planning, recoveries from the first again
    assert nav.state == PLANNING and nav.recovery_index == 0 and nav.plan is None and nav.goal == (5.0, 4.0, 0.0)
    cmd, st = nav.step(1.0, (3.0, 3.0, 0.0), (0.0, 0.0), grid, grid)
    assert st.state == CONTROLLING and np.allclose(st.plan[-1], (5.0, 4.0))
    nav.cancel()
    cmd, st = nav.step(1.1, (3.0, 3.0, 0.0), (0.3, 0.0), grid, grid)
    assert st.state == IDLE and (cmd.v, cmd.w) == (0.0, 0.0) and nav.goal is None


def test_missing_and_bad_input_stop_the_robot():
    grid = open_grid()
    nav = Navigator(NavigatorConfig(planner_patience=0.5, recovery_behavior_enabled=False), theta_star(), FailingPlanner())
    nav.set_goal((6.0, 3.0, 0.0), 0.0)
    cmd, st = nav.step(0.0, (math.nan, 3.0, 0.0), (0.0, 0.0), grid, grid)
    assert (cmd.v, cmd.w) == (0.0, 0.0) and "finite robot pose" in st.message and st.state == PLANNING
    cmd, st = nav.step(0.1, (1.5, 3.0, 0.0), (0.0, 0.0), None, None)
    assert "waiting for the global costmap" in st.message
    _, st = nav.step(1.0, (1.5, 3.0, 0.0), (0.0, 0.0), None, None)
    assert st.state == ABORTED and "no global costmap" in st.message


def test_config_and_goal_errors():
    with pytest.raises(ConfigError, match="recovery_behaviors"):
        NavigatorConfig(recovery_behaviors=["dance"])
    with pytest.raises(ConfigError, match="controller_frequency"):
        NavigatorConfig(controller_frequency=0.0)
    with pytest.raises(ConfigError, match="planner_patience"):
        NavigatorConfig(planner_patience=math.inf)
    nav = Navigator(NavigatorConfig(), theta_star(), FailingPlanner())
    with pytest.raises(NavigationError, match="goal"):
        nav.set_goal((1.0, math.nan, 0.0), 0.0)
    with pytest.raises(NavigationError, match="base_local_planner"):
        create_planners("npfield_ros1/ThetaStar", "npfield_ros1/Nope", PLANNERS_YAML, 0.2, 0.1)


def test_grid_helpers():
    grid = open_grid()
    assert goal_problem(grid, (3.0, 3.0)) == ""
    assert "unknown" in goal_problem(GridMap(np.full((10, 10), -1, np.int8), 0.1), (0.5, 0.5))
    assert disc_free(grid, (3.0, 3.0), 0.6) and not disc_free(grid, (0.5, 3.0), 0.6)
    assert footprint_free(grid, FOLDED, (3.0, 3.0, 0.3)) and not footprint_free(grid, FOLDED, (0.4, 3.0, 0.0))
    # A local window, rotated by 90 degrees and shifted, with one lethal cell and unknown elsewhere.
    local = np.full((20, 20), -1, np.int8)
    local[5, 10] = 100  # centre (1.05, 0.55) in the local frame
    local[0:3, 0:3] = 0
    out = overlay(grid, GridMap(local, 0.1), (4.0, 2.0, math.pi / 2))
    # (1.05, 0.55) rotated by 90 degrees -> (-0.55, 1.05), + (4, 2) -> (3.45, 3.05)
    assert out.data[30, 34] == 100 and grid.data[30, 34] == 0
    assert np.count_nonzero(out.data != grid.data) == 1  # unknown local cells keep the map's value


def test_rotate_stops_when_the_disc_fills():
    from npfield_ros1.navigation.config import RotateConfig
    from npfield_ros1.navigation.recovery import RotateRecovery

    grid = open_grid()
    r = RotateRecovery(RotateConfig(), FOLDED)
    r.start(0.0, (3.0, 3.0, 0.0), grid)
    cmd, done = r.step(0.1, (3.0, 3.0, 0.0), grid)
    assert not done and cmd.w > 0
    grid.data[30, 35] = 100  # a walker's cell 0.5 m from the centre
    cmd, done = r.step(0.2, (3.0, 3.0, 0.08), grid)
    assert done and (cmd.v, cmd.w) == (0.0, 0.0) and "no longer free" in r.note


def test_recovery_checks_use_the_cells_squares():
    """A corner 2 cm into a cell square with no cell centre inside the footprint or the
    disc is not free (the simulator's contact rule)."""
    import numpy as np

    from npfield_ros1.maps import GridMap
    from npfield_ros1.navigation import disc_free, footprint_free

    data = np.zeros((40, 40), np.int8)
    data[:, 30] = 100  # a wall: squares x in [3.0, 3.1)
    grid = GridMap(data, 0.1)
    fp = [[-0.5, -0.33], [0.5, -0.33], [0.5, 0.33], [-0.5, 0.33]]
    assert footprint_free(grid, fp, (2.45, 2.0, 0.0))  # front edge at 2.95
    assert not footprint_free(grid, fp, (2.52, 2.0, 0.0))  # front edge 2 cm into the square
    assert disc_free(grid, (2.35, 2.0), 0.6)  # reaches 2.95
    assert not disc_free(grid, (2.42, 2.0), 0.6)  # reaches 3.02: into the square, no centre (3.05) inside


def test_the_local_planner_drives_the_costmaps_footprint():
    from helpers import ARM

    glob, local = create_planners("npfield_ros1/ThetaStar", "npfield_ros1/MPPI", PLANNERS_YAML, 0.2, 0.1, footprint=ARM)
    assert local.cfg.footprint == ARM
    assert glob.cfg.footprint_path.footprint == ARM  # the global path is checked for the same body


def test_the_local_planner_is_told_its_commands_delay():
    # No delay given (the node): the plugin's last compute time; given (the benchmark): that.
    class Recording(FailingPlanner):
        delays = []

        def compute_velocity_commands(self, state, world):
            self.delays.append(world.delay)
            return VelocityCommand(0.1, 0.0), {"status": "ok", "ok": True}

    ticks = iter(np.arange(0.0, 100.0, 0.04))  # each reading 40 ms after the previous one
    local = Recording()
    nav = Navigator(NavigatorConfig(), theta_star(), local, clock=lambda: float(next(ticks)))
    grid = open_grid()
    nav.set_goal((6.0, 3.0, 0.0), 0.0)
    for k in range(4):
        nav.step(0.1 * k, (1.0, 3.0, 0.0), (0.0, 0.0), grid, grid)
    assert local.delays[0] == 0.0 and np.allclose(local.delays[1:], 0.04)
    nav.step(0.5, (1.0, 3.0, 0.0), (0.0, 0.0), grid, grid, delay=0.07)
    assert local.delays[-1] == 0.07


def test_a_plan_made_on_the_planners_thread_never_holds_up_a_cycle():
    # move_base's planner thread: a 0.3 s plan, cycles at 10 Hz meanwhile (zero cmd_vel),
    # then the plan is followed; a new goal while a plan is made discards the old one.
    import threading
    import time
    from concurrent.futures import ThreadPoolExecutor

    class Slow:
        def __init__(self):
            self.inner, self.gate, self.goals = theta_star(), threading.Event(), []

        def make_plan(self, grid, start, goal):
            self.goals.append(tuple(goal))
            self.gate.wait(5.0)
            return self.inner.make_plan(grid, start, goal)

    slow = Slow()
    grid = open_grid()
    with ThreadPoolExecutor(max_workers=1) as pool:
        nav = Navigator(NavigatorConfig(), slow, FailingPlanner(), planner_pool=pool)
        nav.set_goal((6.0, 3.0, 0.0), 0.0)
        for k in range(3):
            t0 = time.perf_counter()
            cmd, st = nav.step(0.1 * k, (1.0, 3.0, 0.0), (0.0, 0.0), grid, grid)
            assert time.perf_counter() - t0 < 0.05 and st.state == PLANNING and (cmd.v, cmd.w) == (0.0, 0.0)
        nav.set_goal((5.0, 4.0, 0.0), 0.3)  # preempted while the first plan is being made
        nav.step(0.4, (1.0, 3.0, 0.0), (0.0, 0.0), grid, grid)
        slow.gate.set()
        for k in range(50):
            _, st = nav.step(0.5 + 0.1 * k, (1.0, 3.0, 0.0), (0.0, 0.0), grid, grid)
            if st.state != PLANNING:
                break
            time.sleep(0.01)
        assert st.state == CONTROLLING and np.allclose(nav.plan[-1], [5.0, 4.0], atol=0.1)
        assert slow.goals == [(6.0, 3.0, 0.0), (5.0, 4.0, 0.0)]
        # The make_plan service's plans go through the same thread.
        assert nav.make_plan(grid, (1.0, 3.0, 0.0), (6.0, 3.0, 0.0)).success


def test_no_recovery_behaviour_moves_the_robot_while_a_walker_is_near():
    # A rotation or back-up cannot dodge: with a walker moving within
    # recovery_walker_range the local planner (whose escapes look at walkers) keeps
    # control, and a behaviour under way stops when one comes near. A person standing by
    # the robot is an obstacle the behaviours are checked against instead.
    from npfield_ros1.geometry import MovingObstacle, ObstacleSet
    from npfield_ros1.navigation.grids import with_people

    grid = open_grid()
    walking = ObstacleSet([MovingObstacle(4.5, 3.0, math.pi, -0.5, 0.0)])  # 1.5 m away, coming
    nav = Navigator(NavigatorConfig(controller_patience=0.5), theta_star(), FailingPlanner())
    nav.set_goal((6.0, 3.0, 0.0), 0.0)
    states = [nav.step(0.1 * k, (3.0, 3.0, 0.0), (0.0, 0.0), grid, grid, walking)[1].state for k in range(40)]
    assert RECOVERING not in states and states[-1] == CONTROLLING  # 4 s, eight times the patience
    k = 40
    while nav.behavior is None or nav.behavior.name != "rotate":  # the walker gone: the behaviours run
        nav.step(0.1 * k, (3.0, 3.0, 0.0), (0.0, 0.0), grid, grid, ObstacleSet())
        k += 1
    cmd, st = nav.step(0.1 * k, (3.0, 3.0, 0.0), (0.0, 0.0), grid, grid, walking)  # a walker comes near mid-rotation
    assert st.state == CONTROLLING and (cmd.v, cmd.w) == (0.0, 0.0) and "walker 1.5 m away" in st.message
    assert nav.behavior is None
    # Standing 0.9 m away (inside the 0.6 m disc the turning body sweeps plus the person's
    # box): the rotation is refused as next to a wall, not started.
    standing = ObstacleSet([MovingObstacle(3.9, 3.0, math.pi, 0.0, 0.0)])
    assert nav._near_walker((3.0, 3.0, 0.0), standing) == ""
    marked = with_people(grid, standing.obstacles)
    assert marked.data[30, 39] == 100 and grid.data[30, 39] == 0 and marked.data[30, 33] == 0

    def turns(people):
        nav2 = Navigator(NavigatorConfig(controller_patience=0.5, recovery_behaviors=["rotate"]), theta_star(),
                         FailingPlanner())
        nav2.set_goal((6.0, 3.0, 0.0), 0.0)
        return [nav2.step(0.1 * k, (3.0, 3.0, 0.0), (0.0, 0.0), grid, grid, people)[0].w for k in range(40)]

    assert any(turns(ObstacleSet())) and not any(turns(standing))
