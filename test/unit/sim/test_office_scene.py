"""config/sim_office.yaml is the world the RTAB-Map doorway rostest
(test/rostest/navigation_rtabmap_office.test) drives through: the generated office still has
the doorway that test names, in a wall that is otherwise closed between the start and the
goal, and Theta* on RTAB-Map's grid of it plans through that doorway. A change to the
office generator fails here, naming the scene, rather than as a slow rostest failure."""

import xml.etree.ElementTree as ET

import numpy as np
import yaml

from helpers import REPO
from npfield_ros1.config import from_dict
from npfield_ros1.maps import resample
from npfield_ros1.planners.theta_star import ThetaStarPlanner
from npfield_ros1.sim.mapping import GlobalMapConfig, rtabmap_grid
from npfield_ros1.sim.world import SimWorld, WorldConfig


def _rostest_params():
    test = ET.parse(REPO / "test" / "rostest" / "navigation_rtabmap_office.test").getroot().find("test")
    params = {p.get("param"): yaml.safe_load(p.text) for p in test.findall("rosparam")}
    return params["goal"], params["door"]


def _world():
    """The world (its constructor checks that the start pose is free) and the whole file."""
    cfg = yaml.safe_load((REPO / "config" / "sim_office.yaml").read_text())
    assert cfg["map_source"] == "rtabmap"
    return SimWorld(from_dict(WorldConfig, cfg["world"], "sim_office.yaml world")), cfg


def test_the_doorway_is_open_in_a_closed_wall_between_start_and_goal():
    world, _ = _world()
    goal, (x_min, x_max, wall_y) = _rostest_params()
    g = world.grid
    occ = g.data >= 50
    row = int((wall_y - g.origin[1]) / g.resolution)
    cols = (np.arange(g.shape[1]) + 0.5) * g.resolution + g.origin[0]
    assert world.pose[1] < wall_y < goal[1]
    door = (cols > x_min) & (cols < x_max)
    assert not occ[row, door].any(), "the doorway x %.2f-%.2f at y %.2f is not free" % (x_min, x_max, wall_y)
    # The wall is closed for at least 1 m on both sides of the doorway.
    for side in ((cols > x_min - 1.0) & (cols < x_min - 0.05), (cols > x_max + 0.05) & (cols < x_max + 1.0)):
        assert occ[row, side].all(), "the wall at y %.2f is open next to the doorway" % wall_y
    # The footprint fits at the goal pose (the world refuses a start that overlaps the map).
    cfg = yaml.safe_load((REPO / "config" / "sim_office.yaml").read_text())["world"]
    SimWorld(from_dict(WorldConfig, dict(cfg, start=list(goal)), "sim_office.yaml world"), grid=g)


def test_theta_star_on_the_rtabmap_grid_plans_through_the_doorway():
    world, cfg = _world()
    goal, (x_min, x_max, wall_y) = _rostest_params()
    grid = rtabmap_grid(world.grid, from_dict(GlobalMapConfig, cfg["global_map"], "sim_office.yaml global_map"))
    plan = ThetaStarPlanner().make_plan(resample(grid, 0.1), world.pose[:2], goal[:2])
    assert plan.success, plan.message
    p = plan.path
    k = np.nonzero(np.sign(p[:-1, 1] - wall_y) != np.sign(p[1:, 1] - wall_y))[0]
    assert len(k) == 1
    a, b = p[k[0]], p[k[0] + 1]
    x = a[0] + (wall_y - a[1]) / (b[1] - a[1]) * (b[0] - a[0])
    assert x_min + 0.33 < x < x_max - 0.33, "the plan crosses y %.2f at x %.2f" % (wall_y, x)
