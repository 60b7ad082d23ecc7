import math

import numpy as np
import pytest

from npfield_ros1.config import ConfigError
from npfield_ros1.maps import GridMap
from npfield_ros1.planners import PlannerError, create_planner, known_planners


def _planner(**cfg):
    return create_planner("npfield_ros1/ThetaStar", cfg)


def test_straight_line_in_free_space():
    grid = GridMap(np.zeros((60, 80), np.int8), 0.1, (-1.0, 2.0))
    r = _planner().make_plan(grid, (0.0, 3.0), (5.0, 6.0))
    assert r.success
    assert len(r.path) == 2  # any-angle: one segment
    assert r.cost == pytest.approx(math.hypot(5.0, 3.0))  # nowhere near a wall: no clearance cost
    np.testing.assert_allclose(r.path[0], (0.0, 3.0))
    np.testing.assert_allclose(r.path[-1], (5.0, 6.0))


def _doorway():
    """A wall across a 6 x 6 m room at y = 3 m with a 1.0 m doorway at x in [2, 3]."""
    data = np.zeros((60, 60), np.int8)
    data[29:31, :20] = data[29:31, 30:] = 100
    return GridMap(data, 0.1)


def test_clearance_cost_centres_the_path_in_a_doorway():
    """The shortest path grazes the doorway's jamb at half the robot width; with the
    clearance cost (costmap_2d-style inflation) it crosses the wall line near the doorway's
    middle."""
    grid = _doorway()
    start, goal = (5.0, 1.0), (5.0, 5.0)  # through the doorway and back: the right jamb is the corner

    def crossing_x(plan):  # x where the path crosses the wall line y = 3 m
        for a, b in zip(plan.path[:-1], plan.path[1:]):
            if (a[1] - 3.0) * (b[1] - 3.0) <= 0:
                return a[0] + (3.0 - a[1]) / (b[1] - a[1]) * (b[0] - a[0])
    # The circle's paths (the body's check would re-plan the slanted crossing).
    plain = _planner(clearance_weight=0.0, footprint_path={"enabled": False}).make_plan(grid, start, goal)
    costed = _planner(footprint_path={"enabled": False}).make_plan(grid, start, goal)
    assert plain.success and costed.success
    assert crossing_x(plain) - 2.5 > 0.12  # grazes the jamb at x = 3 m (0.33 m + a corner cut)
    assert abs(crossing_x(costed) - 2.5) < 0.08
    assert plain.cost <= costed.cost < 1.05 * plain.cost  # the price: a slightly longer path


def test_map_edge_counts_as_unknown():
    grid = GridMap(np.zeros((50, 50), np.int8), 0.1)
    r = _planner().make_plan(grid, (2.5, 2.5), (4.85, 2.5))  # 0.15 m from the edge
    assert not r.success and "half the robot width" in r.message
    assert _planner(unknown_is_occupied=False).make_plan(grid, (2.5, 2.5), (4.85, 2.5)).success


def test_detour_around_wall_keeps_half_width_clearance():
    data = np.zeros((60, 80), np.int8)
    data[0:45, 38:42] = 100  # wall from the bottom, gap at the top
    grid = GridMap(data, 0.1)
    p = _planner(robot_width=0.66)
    r = p.make_plan(grid, (1.0, 1.0), (7.0, 1.0))
    assert r.success and len(r.path) > 2
    assert r.cost > 2 * math.hypot(3.0, 3.8)  # has to climb over the inflated wall end at y = 4.83 m
    # Every point along the polyline stays out of the inflated wall.
    blocked = p.inflated(grid)
    for a, b in zip(r.path[:-1], r.path[1:]):
        for t in np.linspace(0, 1, 200):
            x, y = a + t * (b - a)
            assert not blocked[int(y / 0.1), int(x / 0.1)]
    # The path stays within the map.
    assert (r.path >= 0).all() and (r.path[:, 0] <= 8.0).all() and (r.path[:, 1] <= 6.0).all()


def test_enclosed_goal_is_refused_as_a_result():
    data = np.zeros((50, 50), np.int8)
    data[20:31, 20] = data[20:31, 30] = 100
    data[20, 20:31] = data[30, 20:31] = 100
    grid = GridMap(data, 0.1)
    r = _planner(robot_width=0.2).make_plan(grid, (0.5, 0.5), (2.55, 2.55))
    assert not r.success and "unreachable" in r.message and r.path is None
    r = _planner().make_plan(grid, (0.5, 0.5), (2.05, 2.55))
    assert not r.success and "obstacle" in r.message
    r = _planner().make_plan(grid, (0.5, 0.5), (9.0, 0.5))
    assert not r.success and "outside" in r.message


def test_registry_errors():
    assert {"npfield_ros1/ThetaStar", "npfield_ros1/MPPI", "npfield_ros1/CIAOStar"} <= set(known_planners())
    with pytest.raises(PlannerError, match=r"unknown planner 'npfield_ros1/DWA' \(known: .*npfield_ros1/ThetaStar"):
        create_planner("npfield_ros1/DWA")
    with pytest.raises(ConfigError, match="unknown field"):
        create_planner("npfield_ros1/ThetaStar", {"robot_widht": 0.5})


def test_package_planners_yaml_builds_every_plugin_config(tmp_path):
    from npfield_ros1.planners import planner_config
    from npfield_ros1.planners.local_common import plugin_config

    from helpers import REPO

    path = REPO / "config" / "planners.yaml"
    section = planner_config("npfield_ros1/ThetaStar", path)
    cfg = _planner(**section).cfg

    def applied(got, want):  # a nested section (footprint_path) key by key
        return all(getattr(got, k) == v for k, v in want.items()) if isinstance(want, dict) else got == want

    assert section and all(applied(getattr(cfg, k), v) for k, v in section.items())  # every key of the file applied
    from npfield_ros1.mpc import MPCConfig
    from npfield_ros1.mpc.ciao import CIAOConfig
    from npfield_ros1.mppi import MPPIConfig
    from npfield_ros1.planners.ciao_planner import CIAOPlannerConfig
    from npfield_ros1.planners.mppi_planner import MPPIPlannerConfig
    from npfield_ros1.planners.npfield_planner import NPFieldPlannerConfig

    for name, cls, key, inner in [("npfield_ros1/NPFieldGPT", NPFieldPlannerConfig, "mpc", MPCConfig),
                                  ("npfield_ros1/MPPI", MPPIPlannerConfig, "mppi", MPPIConfig),
                                  ("npfield_ros1/CIAOStar", CIAOPlannerConfig, "ciao", CIAOConfig)]:
        cfg = plugin_config(planner_config(name, path), cls, key, inner, name)
        assert isinstance(getattr(cfg, key), inner)
    with pytest.raises(PlannerError, match="unknown planner 'npfield_ros1/DWA'"):
        planner_config("npfield_ros1/DWA", path)
    (tmp_path / "p.yaml").write_text("npfield_ros1/ThetaStar: {}\n")
    with pytest.raises(PlannerError, match="p.yaml: no section for planner 'npfield_ros1/MPPI'"):
        planner_config("npfield_ros1/MPPI", tmp_path / "p.yaml")
