"""The simulated world: walkers' schedules, the laser ray-cast, the base's limits and
collisions, odometry drift with an exact map -> odom, the SLAM interfaces' grids."""

import math

import numpy as np
import pytest

from npfield_ros1.config import ConfigError
from npfield_ros1.geometry import MovingObstacle
from npfield_ros1.maps import GridMap
from npfield_ros1.sim.laser import LaserConfig, cast_boxes, cast_grid, scan
from npfield_ros1.sim.mapping import GlobalMapConfig, LocalGridConfig, cartographer_grid, local_grid, rtabmap_grid
from npfield_ros1.sim.walkers import Walker, WalkerConfig
from npfield_ros1.sim.world import SimWorld, WorldConfig, WorldMapConfig, compose


def test_walker_pingpong_pause_and_once():
    w = Walker(WalkerConfig(waypoints=[[0, 0], [2, 0]], speed=1.0, pause=1.0), 1)
    assert w.state(0.5)[:2] == pytest.approx((0.5, 0.0))
    assert w.state(2.5)[3:] == (0.0, 0.0)  # standing at the far end
    assert w.state(2.5)[2] == pytest.approx(0.0)  # still facing the way it walked
    x, y, th, vx, vy = w.state(3.5)
    assert (x, vx) == pytest.approx((1.5, -1.0)) and abs(abs(th) - math.pi) < 1e-9
    assert w.state(6.0 + 0.25)[0] == pytest.approx(0.25)  # period 6 s: walk, pause, back, pause
    once = Walker(WalkerConfig(waypoints=[[0, 0], [1, 1]], speed=1.0, mode="once", start_delay=1.0), 2)
    assert once.state(0.5)[:2] == (0.0, 0.0)
    assert once.state(100.0)[:2] == pytest.approx((1.0, 1.0)) and once.state(100.0)[3:] == (0.0, 0.0)
    with pytest.raises(ConfigError, match="waypoints"):
        WalkerConfig(waypoints=[[0, 0]])
    with pytest.raises(ConfigError, match="mode"):
        WalkerConfig(waypoints=[[0, 0], [1, 0]], mode="zigzag")


def test_laser_hits_walls_and_boxes_exactly():
    occ = np.zeros((100, 100), bool)
    occ[:, 80:] = True  # a wall at x = 4.0 m (0.05 m cells)
    d = cast_grid(occ, 0.05, (0.0, 0.0), (1.0, 2.5), np.array([0.0, math.pi]), 10.0)
    assert d[0] == pytest.approx(3.0, abs=0.0125 + 1e-9)  # a quarter cell
    assert d[1] == np.inf  # nothing behind within the grid
    box = MovingObstacle(2.0, 2.5, 0.0, length=0.7, width=0.5)
    b = cast_boxes([box], 0.0, (1.0, 2.5), np.array([0.0, math.atan2(0.2, 1.0), math.pi / 2]))
    assert b[0] == pytest.approx(0.65)
    assert b[1] == pytest.approx(math.hypot(0.65, 0.65 * 0.2))  # hits the near face at y = 2.63
    assert b[2] == np.inf
    cfg = LaserConfig(noise=0.0)
    assert cfg.beams == 541 and cfg.angles[-1] - cfg.angles[0] == pytest.approx(math.radians(270))
    r = scan(cfg, occ, 0.05, (0, 0), (1.0 - 0.2206, 2.5, 0.0), [box], 0.0, np.random.default_rng(0))
    assert r[270] == pytest.approx(0.65)  # the middle beam points ahead


def _hall(**kw):
    return WorldConfig(map=WorldMapConfig(generator="empty", size=8.0), start=[2.0, 4.0, 0.0], **kw)


def test_base_limits_wall_collision_and_odometry():
    w = SimWorld(_hall())
    assert w.command(5.0, 0.0)
    for _ in range(10):  # 0.2 s at 3 m/s^2
        w.step()
    assert w.v == pytest.approx(0.6, abs=1e-9)
    for _ in range(200):
        w.step()
    assert w.v <= 1.0 + 1e-12  # the controller's max_velocity
    # Driven at the east wall (x = 7.5) the base stops there and the flag fires.
    t_end = w.t + 10.0
    while w.t < t_end and not w.collided:
        w.command(1.0, 0.0)
        w.step()
    assert w.collided and w.collisions == 1 and w.v == 0.0
    assert w.pose[0] + 0.5 <= 7.5 + 0.025  # cell-centre convention: up to half a cell into the wall's first cell
    assert not w.command(float("nan"), 0.0)
    # map -> odom composes odometry to the truth, while odometry itself has drifted.
    mx = compose(w.map_to_odom, w.odom)
    assert mx == pytest.approx(w.pose, abs=1e-9)
    assert abs(w.odom[2]) > 0.0


def test_watchdog_stops_the_base():
    w = SimWorld(_hall())
    w.command(0.5, 0.0)
    for _ in range(50):
        w.step()
    for _ in range(25):  # 0.5 s with no command: > cmd_vel_timeout + ramp-down
        w.step()
    assert w.v == 0.0


def test_start_inside_a_wall_rejected():
    with pytest.raises(ConfigError, match="overlaps"):
        SimWorld(WorldConfig(map=WorldMapConfig(generator="empty", size=8.0), start=[0.2, 4.0, 0.0]))


def test_clearance_to_walkers_and_collision_with_walker():
    walker = WalkerConfig(waypoints=[[6.0, 4.0], [1.0, 4.0]], speed=1.0, mode="once")
    cfg = _hall(walkers=[walker])
    cfg.start = [4.0, 4.0, 0.0]  # 3 m from the walls, 1.15 m from the walker
    w = SimWorld(cfg)
    assert w.clearance == pytest.approx(6.0 - 0.35 - 4.5, abs=1e-6)
    for _ in range(100):  # t = 2 s: the walker's box overlaps the robot's
        w.step()
    assert w.collided and w.collisions == 1 and w.clearance == 0.0
    for _ in range(100):  # it walked through and on: contact over, still counted
        w.step()
    assert not w.collided and w.collisions == 1


def test_slam_grids_conventions():
    data = np.zeros((80, 80), np.int8)
    data[:10, :] = 100  # a thick wall: its far side is never observed
    world = GridMap(data, 0.05)
    cart = cartographer_grid(world, GlobalMapConfig())
    v = cart.data
    assert v.shape == (80, 80) and cart.resolution == 0.05
    assert np.all(v[:3, :] == -1)  # deep inside the wall
    assert set(np.unique(v[20:, :])) <= set(range(10, 26))  # free: p in [0.1, 0.25]
    assert np.all((v[8:10, :] >= 75) & (v[8:10, :] <= 97))  # observed wall surface
    rt = rtabmap_grid(world, GlobalMapConfig())
    assert set(np.unique(rt.data)) == {-1, 0, 100}
    coarse = GridMap(data[::2, ::2].copy(), 0.1)  # resampled to 0.05 m
    assert cartographer_grid(coarse, GlobalMapConfig()).shape == (80, 80)


def test_local_grid_from_scan():
    ang = np.linspace(-0.5, 0.5, 11)
    r = np.full(11, np.inf)
    r[5] = 2.0
    r[0] = np.nan
    g = local_grid(LocalGridConfig(size=6.0, resolution=0.05), (10.0, 10.0, 0.0), ang, r, 10.0)
    assert g.shape == (120, 120)
    assert g.origin[0] == pytest.approx(7.0) and g.origin[1] == pytest.approx(7.0)
    c, rr = int((12.0 - 7.0) / 0.05), int((10.0 - 7.0) / 0.05)
    assert g.data[rr, c] == 100 and g.data[rr, c - 10] == 0
    assert (g.data == -1).sum() > 0.9 * 120 * 120 - 11 * 60
