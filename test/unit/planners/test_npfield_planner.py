"""The NPField plugins: live tuning (validated like the YAML, all or nothing) and planning
from the state a delayed command meets."""

import numpy as np
import pytest

from npfield_ros1.config import ConfigError
from npfield_ros1.maps import GridMap
from npfield_ros1.planners import RobotState, World, create_planner


@pytest.fixture(scope="module")
def planner():
    return create_planner("npfield_ros1/NPFieldDynamicMLP", {})


def test_reconfigure_changes_speed_and_limits_at_the_next_cycle(planner):
    before = planner.tunable()
    planner.set_plan(np.array([[1.0, 3.0], [9.0, 3.0]]))
    grid = GridMap(np.zeros((60, 100), np.int8), 0.1)
    state = RobotState(1.0, 3.0, 0.0, 0.5, 0.0)
    planner.compute_velocity_commands(state, World(grid, t=0.0))
    got = planner.reconfigure({"speed": 0.2, "limits_v_max": 0.3, "w_obstacle": 8.0})
    assert got["speed"] == 0.2 and got["limits_v_max"] == 0.3 and got["w_obstacle"] == 8.0
    assert planner.mpc.cfg.limits.v_max == 0.3 and planner.mpc.sqp.cfg.w_obstacle == 8.0
    assert planner.mpc.plan is not None  # the warm start survives
    cmd, _ = planner.compute_velocity_commands(state, World(grid, t=0.1))
    assert cmd.v <= 0.3 + 1e-9  # the new limit holds from this cycle on
    planner.reconfigure(before)
    assert planner.tunable() == before


@pytest.mark.parametrize("bad", [{"people_speed": 0.9}, {"limits_v_max": -1.0}, {"speed": 0.45, "limits_v_max": 0.3},
                                 {"horizon": 5}, {"wall_margin": -0.1}])
def test_a_bad_set_is_refused_and_changes_nothing(planner, bad):
    before, mpc = planner.tunable(), planner.mpc
    with pytest.raises(ConfigError):
        planner.reconfigure(bad)
    assert planner.tunable() == before and planner.mpc is mpc


def test_check_tuning_validates_without_applying(planner):
    before = planner.tunable()
    assert planner.check_tuning({"speed": 0.3}).speed == 0.3
    assert planner.tunable() == before


def test_delayed_drives_the_robot_and_the_walkers_on_for_the_delay():
    import math

    from npfield_ros1.geometry import MovingObstacle, ObstacleSet
    from npfield_ros1.planners.local_common import delayed

    grid = GridMap(np.zeros((60, 100), np.int8), 0.1)
    walker = MovingObstacle(5.0, 3.0, math.pi, -1.2, 0.0)
    state = RobotState(1.0, 3.0, 0.0, 0.5, 0.0)
    s, w = delayed(state, World(grid, ObstacleSet([walker]), t=2.0, delay=0.1))
    assert np.allclose([s.x, s.y, s.theta, s.v], [1.05, 3.0, 0.0, 0.5])
    assert np.isclose(w.obstacles.obstacles[0].x, 4.88) and np.isclose(w.t, 2.1) and w.delay == 0.0
    # Turning: on the arc (a quarter circle of radius 1 m in pi/2 s).
    s, _ = delayed(RobotState(0.0, 0.0, 0.0, 1.0, 1.0), World(grid, delay=math.pi / 2))
    assert np.allclose([s.x, s.y, s.theta], [1.0, 1.0, math.pi / 2])
    same = World(grid, t=1.0)
    assert delayed(state, same) == (state, same)  # no delay: nothing moves


def test_the_plan_starts_where_the_delayed_command_meets_the_robot(planner):
    grid = GridMap(np.zeros((60, 100), np.int8), 0.1)
    planner.set_plan(np.array([[1.0, 3.0], [9.0, 3.0]]))
    state = RobotState(2.0, 3.0, 0.0, 0.5, 0.0)
    _, info = planner.compute_velocity_commands(state, World(grid, t=0.0, delay=0.2))
    planner.set_plan(np.array([[1.0, 3.0], [9.0, 3.0]]))
    _, info0 = planner.compute_velocity_commands(state, World(grid, t=0.0))
    # The predicted plan's stages: 0.1 m (0.5 m/s for 0.2 s) further along with the delay.
    assert np.isclose(info["predicted"][0, 0] - info0["predicted"][0, 0], 0.1, atol=0.03)
