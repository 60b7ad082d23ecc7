import numpy as np
import pytest

from npfield_ros1.planners import create_planner
from npfield_ros1.sim.scenarios import make_scenario


@pytest.mark.parametrize("name", ["office", "city"])
def test_scene_ends_keep_clear_of_the_map_edge(name):
    """Beyond the map's edge is unknown: a start or goal nearer than the clearance could not
    be reached heading outwards (the body is 1.0 m long), so the scenes never put one there,
    and Theta* plans between them."""
    for seed in range(4):
        grid, start, goal, _ = make_scenario(name, seed)
        h, w = grid.shape
        for x, y in (start[:2], goal):
            assert min(x, y, w * grid.resolution - x, h * grid.resolution - y) > 0.7
        # The circle's route (office seed 1 passes a 0.8 m slot the body cannot turn into
        # with the footprint check's 16 headings: that plan says so).
        circle = create_planner("npfield_ros1/ThetaStar", {"footprint_path": {"enabled": False}})
        assert circle.make_plan(grid, start, goal).success
