"""MPPI and CIAO* plugin interface: calls out of order and bad inputs are refused by name.
Their closed-loop runs are in test/integration/planners."""

import numpy as np
import pytest

from npfield_ros1.config import ConfigError
from npfield_ros1.maps import GridMap
from npfield_ros1.planners import PlannerError, RobotState, World, create_planner


def test_interface_errors():
    p = create_planner("npfield_ros1/CIAOStar", {})
    grid = GridMap(np.zeros((20, 20), np.int8), 0.1)
    with pytest.raises(PlannerError, match="before set_plan"):
        p.compute_velocity_commands(RobotState(1, 1, 0), World(grid))
    with pytest.raises(PlannerError, match="NaN"):
        p.set_plan([[0, 0], [float("nan"), 1]])
    p.set_plan([[0.5, 0.5], [1.5, 0.5]])
    assert p.is_goal_reached(RobotState(1.4, 0.5, 0)) and not p.is_goal_reached(RobotState(0.5, 0.5, 0))
    with pytest.raises(ConfigError, match="unknown critic"):
        create_planner("npfield_ros1/MPPI", {"mppi": {"critics": {"teleport": 1.0}}})
