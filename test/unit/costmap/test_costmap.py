"""The costmap_2d-compatible costmap: cost values, layers, rolling window, publication."""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from npfield_ros1.config import ConfigError
from npfield_ros1.costmap import (FREE_SPACE, INSCRIBED_INFLATED_OBSTACLE, LETHAL_OBSTACLE, NO_INFORMATION,
                                  CostmapError, CostmapTopicPair, LayeredCostmap, to_occupancy)
from npfield_ros1.costmap.costs import footprint_radii, pad_footprint
from npfield_ros1.costmap.layers.inflation import inflation_cost
from npfield_ros1.geometry import MovingObstacle
from npfield_ros1.maps import GridMap

REPO = Path(__file__).resolve().parents[3]
FP = [[-0.5, -0.33], [-0.5, 0.33], [0.5, 0.33], [0.5, -0.33]]


def _husky(which):
    common = yaml.safe_load((REPO / "config" / "costmap_common.yaml").read_text())
    common.update(yaml.safe_load((REPO / "config" / ("costmap_%s.yaml" % which)).read_text()))
    return common


def _local(**over):
    d = {"global_frame": "map", "rolling_window": True, "width": 6.0, "height": 6.0, "resolution": 0.05,
         "footprint": FP, "obstacle_range": 5.5, "raytrace_range": 6.0,
         "plugins": [{"name": "obstacles", "type": "obstacle"}, {"name": "dyn", "type": "dynamic_obstacles"}],
         "obstacles": {"observation_sources": "laser", "laser": {"data_type": "LaserScan", "clearing": True,
                                                                 "marking": True, "inf_is_valid": True}}}
    d.update(over)
    return LayeredCostmap(d, name="local_costmap")


def _scan_of_wall(x_wall, n=181, fov=math.pi / 2):
    """Ranges from a sensor at the origin, heading +x, to the line x = x_wall."""
    a = np.linspace(-fov / 2, fov / 2, n)
    return a, np.where(np.isfinite(x_wall), x_wall / np.cos(a), np.inf)


def test_translation_table_is_costmap_2ds():
    c = np.arange(256, dtype=np.uint8)
    t = to_occupancy(c)
    assert (t[0], t[253], t[254], t[255]) == (0, 99, 100, -1)
    assert t[1] == 1 and t[252] == 98 and t[127] == 1 + 97 * 126 // 251


def test_husky_costmap_configs_load_as_they_are():
    local, glob = LayeredCostmap(_husky("local")), LayeredCostmap(_husky("global"))
    assert [l.name for l in local.layers] == ["static", "obstacles_laser", "dynamic_obstacles", "inflation"]
    assert [l.name for l in glob.layers] == ["static", "inflation"]
    assert local.master.shape == (200, 200) and local.master.resolution == 0.05
    src = local.layer("obstacles_laser").cfg.sources["laser"]
    assert (src.topic, src.obstacle_range, src.raytrace_range, src.inf_is_valid) == ("front/scan", 5.5, 6.0, True)
    # The padded Husky footprint: inscribed 0.34 m, circumscribed hypot(0.51, 0.34).
    assert local.inscribed_radius == pytest.approx(0.34)
    assert local.circumscribed_radius == pytest.approx(math.hypot(0.51, 0.34))
    with pytest.raises(ConfigError, match="unknown parameters widht"):
        LayeredCostmap(dict(_husky("local"), widht=3.0))
    with pytest.raises(ConfigError, match="unknown layer type"):
        LayeredCostmap(dict(_husky("local"), plugins=[{"name": "x", "type": "costmap_2d::VoxelGrid"}]))


def test_footprint_padding_and_radii():
    np.testing.assert_allclose(pad_footprint([[1.0, 0.0], [0.0, -2.0]], 0.1), [[1.1, 0.0], [0.0, -2.1]])
    assert footprint_radii(FP) == pytest.approx((0.33, math.hypot(0.5, 0.33)))


def test_marking_and_clearing_by_ray_tracing():
    cm = _local()
    lay = cm.layer("obstacles")
    a, r = _scan_of_wall(2.0)
    lay.add_scan("laser", 0.0, (0.0, 0.0, 0.0), a, r, 0.05, 10.0)
    cm.update((0.0, 0.0, 0.0), 0.0)
    m = cm.master
    rc = m.world_to_cell([[2.02, 0.0], [2.02, 0.5]])
    assert (m.costs[rc[:, 0], rc[:, 1]] == LETHAL_OBSTACLE).all()
    assert m.costs[m.world_to_cell([[1.0, 0.0]])[0][0], m.world_to_cell([[1.0, 0.0]])[0][1]] == FREE_SPACE
    # The wall goes: the next scan sees through it (no return: +inf, valid), and the rays clear it.
    a, r = _scan_of_wall(np.inf)
    lay.add_scan("laser", 0.1, (0.0, 0.0, 0.0), a, r, 0.05, 10.0)
    cm.update((0.0, 0.0, 0.0), 0.1)
    assert (m.costs[rc[:, 0], rc[:, 1]] == FREE_SPACE).all()
    assert (cm.master.costs != LETHAL_OBSTACLE).all()


def test_no_walker_trail():
    """A walker crossing in front of the laser while tracked leaves no marks behind."""
    cm = _local()
    lay, dyn = cm.layer("obstacles"), cm.layer("dyn")
    for k in range(12):
        t = 0.2 * k
        y = -1.2 + 0.2 * k  # crossing at x = 2 m, 1 m/s
        walker = MovingObstacle(2.0, y, math.pi / 2, 0.0, 1.0, 0.5, 0.5)
        # Laser returns on the walker's near face (x = 1.75) only where it is.
        a = np.linspace(-1.0, 1.0, 401)
        hit_y = 1.75 * np.tan(a)
        r = np.where(np.abs(hit_y - y) <= 0.25, 1.75 / np.cos(a), np.nan)
        lay.add_scan("laser", t, (0.0, 0.0, 0.0), a, r, 0.05, 10.0)
        dyn.set_obstacles([walker], t)
        cm.update((0.0, 0.0, 0.0), t)
    m = cm.master
    lethal = np.argwhere(m.costs == LETHAL_OBSTACLE)
    centres = m.origin + (lethal[:, ::-1] + 0.5) * m.resolution
    # Only the walker's current box is lethal: nothing along its past track.
    assert len(lethal) > 0
    assert np.all(np.abs(centres[:, 1] - (-1.2 + 0.2 * 11)) <= 0.26)


def test_inflation_values_are_costmap_2ds_formula():
    d = {"global_frame": "map", "width": 4.0, "height": 4.0, "resolution": 0.05, "footprint": FP,
         "footprint_padding": 0.0, "plugins": [{"name": "static", "type": "static"}, {"name": "inflation", "type": "inflation"}],
         "inflation": {"inflation_radius": 1.0, "cost_scaling_factor": 10.0}}
    cm = LayeredCostmap(d)
    data = np.zeros((80, 80), np.int8)
    data[40, 40] = 100
    cm.layer("static").set_map(GridMap(data, 0.05))
    cm.update((1.0, 1.0, 0.0))
    c = cm.master.costs
    inscribed = 0.33
    for dr, dc in [(0, 1), (0, 5), (3, 4), (0, 7), (6, 8), (0, 12), (12, 16), (0, 20), (0, 21)]:
        dist = math.hypot(dr, dc)
        if dist > 20:
            want = FREE_SPACE
        elif dist * 0.05 <= inscribed:
            want = INSCRIBED_INFLATED_OBSTACLE
        else:
            want = int(252 * math.exp(-10.0 * (dist * 0.05 - inscribed)))
        assert c[40 + dr, 40 + dc] == want, (dr, dc)
    assert c[40, 40] == LETHAL_OBSTACLE
    assert inflation_cost([0.0], 0.05, inscribed, 10.0)[0] == LETHAL_OBSTACLE


def test_static_layer_interprets_values_and_updates():
    d = {"global_frame": "map", "resolution": 0.05, "footprint": FP, "track_unknown_space": True,
         "plugins": [{"name": "static", "type": "costmap_2d::StaticLayer"}], "static": {"subscribe_to_updates": True}}
    cm = LayeredCostmap(d)
    s = cm.layer("static")
    data = np.array([[0, 30, 65, 100], [-1, 99, 0, 0]], np.int8)
    s.set_map(GridMap(data, 0.05, (1.0, 2.0)))
    cm.update((1.05, 2.05, 0.0))
    assert cm.master.shape == (2, 4) and np.allclose(cm.master.origin, (1.0, 2.0))  # took the map's geometry
    assert cm.master.costs.tolist() == [[0, 0, 0, 254], [255, 0, 0, 0]]
    s.apply_update(2, 0, 2, 2, np.array([100, 0, 0, 100], np.int8))
    cm.update((1.05, 2.05, 0.0))
    assert cm.master.costs.tolist() == [[0, 0, 254, 0], [255, 0, 0, 254]]
    with pytest.raises(CostmapError, match="outside"):
        s.apply_update(3, 0, 2, 1, [0, 0])
    # A map of another size re-allocates the costmap.
    s.set_map(GridMap(np.zeros((5, 7), np.int8), 0.1))
    cm.update((0.1, 0.1, 0.0))
    assert cm.master.shape == (5, 7) and cm.master.resolution == 0.1 and (cm.master.costs == 0).all()


def test_rolling_window_keeps_its_data_when_it_moves():
    cm = _local()
    lay = cm.layer("obstacles")
    a, r = _scan_of_wall(2.0)
    lay.add_scan("laser", 0.0, (0.0, 0.0, 0.0), a, r, 0.05, 10.0)
    cm.update((0.0, 0.0, 0.0), 0.0)
    before = np.argwhere(cm.master.costs == LETHAL_OBSTACLE)
    wall = cm.master.origin + (before[:, ::-1] + 0.5) * 0.05
    lay.buffers["laser"].clear()  # no new observation: only the move
    cm.update((0.73, 0.41, 0.0), 0.1)
    assert np.allclose(cm.master.origin, (0.73 - 3.0, 0.41 - 3.0), atol=0.05)
    after = np.argwhere(cm.master.costs == LETHAL_OBSTACLE)
    wall_after = cm.master.origin + (after[:, ::-1] + 0.5) * 0.05
    inside = (wall[:, 0] >= cm.master.origin[0]) & (wall[:, 1] >= cm.master.origin[1])
    assert sorted(map(tuple, np.round(wall[inside], 6))) == sorted(map(tuple, np.round(wall_after, 6)))


def test_update_messages_reassemble_to_the_full_grid():
    cm = _local()
    lay = cm.layer("obstacles")
    pair = CostmapTopicPair()
    rng = np.random.default_rng(0)
    kinds = []
    for k in range(8):
        a, r = _scan_of_wall(1.0 + 0.3 * k + 0.1 * rng.random())
        lay.add_scan("laser", 0.1 * k, (0.0, 0.0, 0.0), a, r, 0.05, 10.0)
        cm.update((0.0, 0.0, 0.0), 0.1 * k)
        pub = cm.publication()
        if pub is None:
            continue
        kinds.append(pub[0])
        if pub[0] == "full":
            pair.on_costmap(pub[1], cm.master.resolution, tuple(cm.master.origin))
        else:
            pair.on_update(*pub[1:5], pub[5].ravel())
        assert np.array_equal(pair.values, cm.occupancy())
    assert kinds[0] == "full" and "update" in kinds
    with pytest.raises(CostmapError, match="outside"):
        pair.on_update(110, 0, 20, 1, np.zeros(20))
    with pytest.raises(CostmapError, match="values"):
        pair.on_update(0, 0, 2, 1, np.zeros(3))


def test_planner_grid_rule():
    pair = CostmapTopicPair()
    v = np.zeros((4, 4), np.int8)
    v[0, 0], v[1, 1], v[2, 2], v[3, 3] = 100, 99, 50, -1
    pair.on_costmap(v, 0.05, (0.0, 0.0))
    g = pair.planner_grid(0.1)
    assert g.shape == (2, 2)
    assert g.data.tolist() == [[100, 0], [0, -1]]  # lethal wins, inflation is free, unknown stays unknown
    assert pair.planner_grid(0.1, unknown_is_occupied=False).data.tolist() == [[100, 0], [0, 0]]


def test_bad_inputs_are_rejected():
    cm = _local()
    lay = cm.layer("obstacles")
    with pytest.raises(CostmapError, match="no observation source"):
        lay.add_scan("sonar", 0.0, (0, 0, 0), [0.0], [1.0], 0.05, 10.0)
    with pytest.raises(CostmapError, match="ranges for"):
        lay.add_scan("laser", 0.0, (0, 0, 0), [0.0, 0.1], [1.0], 0.05, 10.0)
    with pytest.raises(CostmapError, match="finite"):
        cm.update((math.nan, 0.0, 0.0))
    with pytest.raises(CostmapError, match="outside"):
        LayeredCostmap({"width": 1e6, "height": 1e6, "resolution": 0.01, "plugins": []})


HUSKY_COMMON = """
footprint: [[-0.5, -0.33], [-0.5, 0.33], [0.5, 0.33], [0.5, -0.33]]
footprint_padding: 0.01

robot_base_frame: base_link
update_frequency: 4.0
publish_frequency: 3.0
transform_tolerance: 0.5

resolution: 0.05

obstacle_range: 5.5
raytrace_range: 6.0

#layer definitions
static:
    map_topic: /map
    subscribe_to_updates: true

obstacles_laser:
    observation_sources: laser
    laser: {data_type: LaserScan, clearing: true, marking: true, topic: front/scan, inf_is_valid: true}

inflation:
    inflation_radius: 1.0
"""
HUSKY_LOCAL = """
global_frame: odom
rolling_window: true
plugins:
  - {name: obstacles_laser, type: "costmap_2d::ObstacleLayer"}
  - {name: inflation, type: "costmap_2d::InflationLayer"}
"""
HUSKY_GLOBAL = """
global_frame: map
rolling_window: false
track_unknown_space: true
plugins: [static: costmap_2d::StaticLayer, inflation: costmap_2d::InflationLayer]
"""


def test_husky_files_verbatim():
    """husky_navigation's own files (as published) load unchanged; move_base.launch adds width/height."""
    common = yaml.safe_load(HUSKY_COMMON)
    local = LayeredCostmap(dict(common, **yaml.safe_load(HUSKY_LOCAL), width=10.0, height=10.0))
    glob = LayeredCostmap(dict(common, **yaml.safe_load(HUSKY_GLOBAL)))
    assert [l.name for l in local.layers] == ["obstacles_laser", "inflation"]
    assert [l.name for l in glob.layers] == ["static", "inflation"]
    assert local.layer("inflation").cfg.inflation_radius == 1.0 and glob.cfg.track_unknown_space


def test_grid_source_marks_and_clears():
    d = {"global_frame": "map", "rolling_window": True, "width": 6.0, "height": 6.0, "footprint": FP,
         "plugins": [{"name": "obs", "type": "obstacle"}],
         "obs": {"observation_sources": "local", "raytrace_range": 6.0,
                 "local": {"data_type": "OccupancyGrid", "marking": True, "clearing": True}}}
    cm = LayeredCostmap(d)
    lay = cm.layer("obs")
    g = np.full((40, 40), -1, np.int8)  # a 2 x 2 m grid at 0.05 m, its frame 1 m ahead, rotated 90 degrees
    g[:, :20] = 0
    g[10, 30] = 100
    lay.add_grid("local", 0.0, GridMap(g, 0.05), pose=(1.0, -1.0, math.pi / 2))
    cm.update((0.0, 0.0, 0.0), 0.0)
    m = cm.master
    # Grid cell (row 10, col 30) centre (1.525, 0.525) in the grid frame -> global (1 - 0.525, -1 + 1.525).
    rc = m.world_to_cell([[1.0 - 0.525, -1.0 + 1.525]])[0]
    assert m.costs[rc[0], rc[1]] == LETHAL_OBSTACLE
    assert (m.costs == LETHAL_OBSTACLE).sum() == 1


def test_static_layer_in_a_rolling_window_follows_the_transform():
    d = {"global_frame": "odom", "rolling_window": True, "width": 4.0, "height": 4.0, "footprint": FP,
         "plugins": [{"name": "static", "type": "static"}]}
    cm = LayeredCostmap(d)
    data = np.zeros((100, 100), np.int8)
    data[50, 60] = 100  # map cell centre (3.025, 2.525)
    s = cm.layer("static")
    s.set_map(GridMap(data, 0.05))
    s.set_transform((1.0, 1.5, 0.0))  # the map frame's origin in odom
    cm.update((4.0, 4.0, 0.0))
    m = cm.master
    rc = m.world_to_cell([[3.025 + 1.0, 2.525 + 1.5]])[0]
    assert m.costs[rc[0], rc[1]] == LETHAL_OBSTACLE and (m.costs == LETHAL_OBSTACLE).sum() == 1


def test_observation_persistence_and_footprint_clearing():
    cm = _local()
    lay = cm.layer("obstacles")
    lay.cfg.sources["laser"].observation_persistence = 0.5
    a = np.array([0.0])
    lay.add_scan("laser", 0.0, (0.0, 0.0, 0.0), a, np.array([2.0]), 0.05, 10.0)
    lay.add_scan("laser", 0.3, (0.0, 0.0, 0.0), a + 0.5, np.array([2.0]), 0.05, 10.0)
    assert len(lay.buffers["laser"]) == 2
    lay.add_scan("laser", 0.9, (0.0, 0.0, 0.0), a - 0.5, np.array([2.0]), 0.05, 10.0)
    assert [o.stamp for o in lay.buffers["laser"]] == [0.9]  # 0.0 and 0.3 are older than 0.5 s
    # A return under the robot's own footprint (noise, a bumper) is cleared by footprint clearing.
    lay.add_scan("laser", 1.0, (0.0, 0.0, 0.0), a, np.array([0.3]), 0.05, 10.0)
    cm.update((0.0, 0.0, 0.0), 1.0)
    rc = cm.master.world_to_cell([[0.3, 0.0]])[0]
    assert cm.master.costs[rc[0], rc[1]] == FREE_SPACE


def test_dynamic_layer_drops_old_tracks():
    cm = _local()
    dyn = cm.layer("dyn")
    dyn.set_obstacles([MovingObstacle(1.5, 0.0, 0.0, 0.0, 0.0, 0.7, 0.5)], 0.0)
    cm.update((0.0, 0.0, 0.0), 0.2)
    assert (cm.master.costs == LETHAL_OBSTACLE).sum() > 50
    cm.update((0.0, 0.0, 0.0), 1.0)  # no new tracks for 1 s > max_age
    assert (cm.master.costs == LETHAL_OBSTACLE).sum() == 0


def test_observations_start_over_when_the_clock_goes_back_and_stay_bounded():
    cm = _local()
    lay = cm.layer("obstacles")
    a = np.array([0.0])
    lay.add_scan("laser", 100.0, (0.0, 0.0, 0.0), a, np.array([2.0]), 0.05, 10.0)
    lay.add_scan("laser", 99.9, (0.0, 0.0, 0.0), a, np.array([1.0]), 0.05, 10.0)  # late: the newest stays
    assert [o.stamp for o in lay.buffers["laser"]] == [100.0]
    lay.add_scan("laser", 70.0, (0.0, 0.0, 0.0), a, np.array([1.5]), 0.05, 10.0)  # a rosbag loop
    assert [o.stamp for o in lay.buffers["laser"]] == [70.0] and lay.last_seen["laser"] == 70.0
    lay.add_scan("laser", 70.1, (0.0, 0.0, 0.0), a, np.array([1.5]), 0.05, 10.0)
    assert [o.stamp for o in lay.buffers["laser"]] == [70.1]
    # Under a persistence window, a driver that stamps every scan 0 keeps at most MAX_KEPT.
    from npfield_ros1.costmap.layers.obstacle import MAX_KEPT

    lay.cfg.sources["laser"].observation_persistence = 1.0
    for _ in range(MAX_KEPT + 50):
        lay.add_scan("laser", 0.0, (0.0, 0.0, 0.0), a, np.array([2.0]), 0.05, 10.0)
    assert len(lay.buffers["laser"]) == MAX_KEPT


def test_footprint_closed_ring_accepted_and_a_bad_one_named():
    ring = FP + [FP[0]]  # first vertex repeated
    np.testing.assert_allclose(sorted(map(tuple, _local(footprint=ring).footprint)),
                               sorted(map(tuple, _local().footprint)))
    with pytest.raises(ConfigError, match=r"local_costmap\.footprint: polygon is self-intersecting"):
        _local(footprint=[[-0.5, -0.33], [0.5, 0.33], [-0.5, 0.33], [0.5, -0.33]])


def test_a_static_map_the_costmap_cannot_take_changes_nothing():
    d = {"global_frame": "map", "resolution": 0.05, "footprint": FP,
         "plugins": [{"name": "static", "type": "costmap_2d::StaticLayer"}]}
    cm = LayeredCostmap(d)
    s = cm.layer("static")
    s.set_map(GridMap(np.zeros((20, 30), np.int8), 0.05))
    with pytest.raises(CostmapError, match="outside 1"):
        s.set_map(GridMap(np.zeros((7100, 7100), np.int8), 0.05))  # over the costmap's 5e7 cells
    assert s.map.shape == (20, 30) and cm.master.shape == (20, 30) and s.maps_received == 1
