"""The tracker on the simulator's laser (no ROS): accuracy, IDs through a crossing,
static-map filtering, births and deaths, bad input."""

import math

import numpy as np
import pytest

from npfield_ros1.config import ConfigError
from npfield_ros1.sim.mapping import GlobalMapConfig, cartographer_grid
from npfield_ros1.sim.walkers import WalkerConfig
from npfield_ros1.sim.world import SimWorld, WorldConfig, WorldMapConfig
from npfield_ros1.tracking import ObstacleTracker, ScanView, TrackerConfig, TrackingError
from npfield_ros1.tracking.tracker import visible_offset


def _run(walkers, seconds=12.0, tracker=TrackerConfig()):
    cfg = WorldConfig(map=WorldMapConfig(generator="empty", size=12.0), start=[2.0, 6.0, 0.0], walkers=walkers)
    w = SimWorld(cfg)
    trk = ObstacleTracker(tracker)
    trk.set_static_map(cartographer_grid(w.grid, GlobalMapConfig()))
    ang = cfg.laser.angles
    log = []
    for k in range(int(seconds * 50)):
        w.step()
        if k % 5 == 4:
            r = w.scan()
            lx, ly, lth = w.laser_pose()
            ok = np.isfinite(r)
            pts = np.column_stack([lx + r[ok] * np.cos(ang[ok] + lth), ly + r[ok] * np.sin(ang[ok] + lth)])
            log.append((w.t, trk.update(pts, (lx, ly), w.t), [wk.state(w.t) for wk in w.walkers]))
    return log


def _matched(log, i):
    out = []
    for t, tracks, gt in log:
        g = gt[i]
        best = min(tracks, key=lambda a: math.hypot(a.x - g[0], a.y - g[1]), default=None)
        if best is not None and math.hypot(best.x - g[0], best.y - g[1]) < 0.5:
            out.append((t, best.id, math.hypot(best.x - g[0], best.y - g[1]), math.hypot(best.vx - g[3], best.vy - g[4]),
                        best.age))
        else:
            out.append((t, None, None, None, None))
    return out


def test_crossing_walkers_tracked_with_stable_ids():
    log = _run([WalkerConfig(waypoints=[[5.0, 3.0], [9.0, 9.0]], speed=0.6, mode="once"),
                WalkerConfig(waypoints=[[5.0, 9.0], [9.0, 3.0]], speed=0.6, mode="once", start_delay=1.2)])
    ids = []
    for i in range(2):
        m = _matched(log, i)
        first = next(k for k, x in enumerate(m) if x[1] is not None)
        assert first <= 5  # confirmed within half a second
        assert all(x[1] is not None for x in m[first:]), "track lost"
        assert len({x[1] for x in m[first:]}) == 1, "id changed"
        ids.append(m[first][1])
        old = [x for x in m if x[4] is not None and x[4] >= 1.0]
        assert np.mean([x[2] for x in old]) < 0.1 and np.mean([x[3] for x in old]) < 0.1
    assert ids[0] != ids[1]


def test_static_points_filtered_and_tracks_die():
    log = _run([WalkerConfig(waypoints=[[5.0, 6.0], [5.0, 6.0001]], speed=1e-4, mode="once")], seconds=1.0)
    assert len(log[-1][1]) == 1  # the walls of the hall make no tracks
    trk = ObstacleTracker(TrackerConfig(max_coast=0.5))
    pts = np.array([[3.0, 0.0], [3.05, 0.1], [3.0, -0.1], [3.05, 0.0]])
    for k in range(4):
        out = trk.update(pts, (0.0, 0.0), 0.1 * k)
    assert len(out) == 1 and out[0].hits == 4
    trk.update(np.zeros((0, 2)), (0.0, 0.0), 0.5)
    assert len(trk.confirmed()) == 1  # coasting
    trk.update(np.zeros((0, 2)), (0.0, 0.0), 1.0)
    assert trk.confirmed() == []
    assert trk.clusters(np.array([[0.0, 0.0], [5.0, 5.0]])) == []  # single points are noise


def _front_laser(ranges=10.0, n=541):
    """A 270 deg laser at the origin facing +x, every beam ending at ``ranges``."""
    fov = math.radians(270.0)
    return ScanView.from_scan(0.0, -0.5 * fov, fov / (n - 1), np.full(n, ranges), 10.0)


def test_scan_view_tells_seen_from_unseen():
    free = _front_laser(np.inf)
    assert free.sees((0, 0), (3.0, 0.0), 0.25)  # ahead, nothing in the way
    assert free.sees((0, 0), (-2.0, 2.05), 0.25)  # 134 deg left: inside the 270 deg
    assert not free.sees((0, 0), (-3.0, 0.0), 0.25)  # straight behind: the blind 90 deg
    assert not free.sees((0, 0), (10.5, 0.0), 0.25)  # beyond range_max
    short = _front_laser(1.0)  # every beam stops at 1 m: anything further is in a shadow
    assert not short.sees((0, 0), (3.0, 0.0), 0.25) and short.sees((0, 0), (1.1, 0.0), 0.25)
    # A clockwise scan (negative increment) is the same scan.
    fov = math.radians(270.0)
    cw = ScanView.from_scan(0.0, 0.5 * fov, -fov / 540, np.full(541, np.inf), 10.0)
    for xy in [(3.0, 0.0), (-2.0, 2.05), (-3.0, 0.0), (0.5, -2.0)]:
        assert cw.sees((0, 0), xy, 0.25) == free.sees((0, 0), xy, 0.25)


def test_a_track_the_scan_cannot_see_coasts_longer():
    cfg = TrackerConfig(max_coast=0.5, max_coast_unseen=2.0)
    pts = np.array([[3.0, 0.0], [3.05, 0.1], [3.0, -0.1], [3.05, 0.0]])
    view = _front_laser(np.inf)
    for sensor_yaw, kept_at_1s in [(0.0, False), (math.pi, True)]:
        trk = ObstacleTracker(cfg)
        for k in range(4):
            trk.update(pts, (0.0, 0.0), 0.1 * k, view)
        assert len(trk.confirmed()) == 1
        followed = trk.confirmed()[0].velocity_std
        # No returns from now on, the laser facing the track (a miss) or turned away from it.
        turned = ScanView.from_scan(sensor_yaw, -0.75 * math.pi, view.increment, view.ranges, 10.0)
        trk.update(np.zeros((0, 2)), (0.0, 0.0), 1.0, turned)
        assert (len(trk.confirmed()) == 1) == kept_at_1s
        if kept_at_1s:  # published with the time since its last measurement
            assert trk.confirmed()[0].unseen == pytest.approx(0.7)
            # ... and a velocity the less certain the longer it coasts (the planner's box widens)
            assert trk.confirmed()[0].velocity_std > 2 * followed > 0
        trk.update(np.zeros((0, 2)), (0.0, 0.0), 2.5, turned)
        assert trk.confirmed() == []  # max_coast_unseen bounds it
    # Unseen, then in view again without a return: dropped at once.
    trk = ObstacleTracker(cfg)
    for k in range(4):
        trk.update(pts, (0.0, 0.0), 0.1 * k, view)
    trk.update(np.zeros((0, 2)), (0.0, 0.0), 1.0, ScanView.from_scan(math.pi, -0.75 * math.pi, view.increment,
                                                                     view.ranges, 10.0))
    assert len(trk.confirmed()) == 1
    trk.update(np.zeros((0, 2)), (0.0, 0.0), 1.1, view)
    assert trk.confirmed() == []


def test_visible_offset_of_a_box():
    # Seen broadside (looking +y at a box heading +x), the points lie on the near long face.
    off = visible_offset(0.7, 0.5, 0.0, np.array([0.0, 1.0]))
    assert off == pytest.approx([0.0, -0.25])
    # Seen end-on, on the near short face.
    assert visible_offset(0.7, 0.5, 0.0, np.array([1.0, 0.0])) == pytest.approx([-0.35, 0.0])


def test_bad_input():
    trk = ObstacleTracker(TrackerConfig())
    with pytest.raises(TrackingError, match="finite"):
        trk.update(np.array([[np.nan, 0.0]]), (0.0, 0.0), 0.0)
    trk.update(np.zeros((0, 2)), (0.0, 0.0), 1.0)
    with pytest.raises(TrackingError, match="backwards"):
        trk.update(np.zeros((0, 2)), (0.0, 0.0), 0.5)
    with pytest.raises(ConfigError, match="gate"):
        TrackerConfig(gate=0.0)


def test_reset_forgets_tracks_and_clock_but_keeps_the_static_map():
    from npfield_ros1.maps import GridMap

    trk = ObstacleTracker(TrackerConfig())
    data = np.zeros((40, 40), np.int8)
    data[0, :] = 100
    trk.set_static_map(GridMap(data, 0.1))
    for k in range(10):  # a box moving along x
        x = 1.0 + 0.03 * k
        pts = np.column_stack([np.full(6, x), np.linspace(2.0, 2.5, 6)])
        trk.update(pts, (0.0, 2.2), 0.1 * k)
    assert trk.tracks and trk.has_map
    trk.reset()
    assert not trk.tracks and trk.t is None and trk.has_map
    trk.update(np.zeros((0, 2)), (0.0, 0.0), 0.0)  # the clock may start over


def test_a_static_map_too_coarse_to_explain_returns_is_refused_and_the_old_one_kept():
    from npfield_ros1.maps import GridMap
    from npfield_ros1.tracking import TrackingError

    trk = ObstacleTracker(TrackerConfig(static_margin=0.2))
    data = np.zeros((40, 40), np.int8)
    data[:, 20] = 100  # a wall at x = 2.0 .. 2.1 m
    trk.set_static_map(GridMap(data, 0.1))
    wall = np.column_stack([np.full(8, 2.05), np.linspace(1.0, 1.7, 8)])
    assert len(trk.dynamic_points(wall)) == 0  # the wall explains its returns
    with pytest.raises(TrackingError, match="10000 m cells"):
        trk.set_static_map(GridMap(np.full((120, 120), 100, np.int8), 1e4))  # a wrong resolution
    assert len(trk.dynamic_points(wall)) == 0  # the previous map is kept


def _speeds(log):
    m = _matched(log, 0)
    return {round(t, 1): math.hypot(tr.vx, tr.vy) for (t, tracks, _), x in zip(log, m) if x[1] is not None
            for tr in tracks if tr.id == x[1]}


def test_a_walker_setting_off_from_standing_is_followed_within_a_few_scans():
    # Stands 4 s in front of the robot, then walks across at 1.2 m/s: the steady model
    # keeps the standing track still, the manoeuvring one follows the start.
    walker = [WalkerConfig(waypoints=[[6.0, 3.0], [6.0, 10.0]], speed=1.2, mode="once", start_delay=4.0)]
    speed = _speeds(_run(walker, seconds=6.0))
    standing = [v for t, v in speed.items() if 2.0 <= t <= 4.0]
    assert standing and max(standing) < 0.15  # planned as standing (the MPC's still_speed)
    assert speed[4.4] > 0.8, speed  # 0.4 s after it set off
    # One model (the manoeuvring one no faster than the steady one) lags behind.
    single = _speeds(_run(walker, seconds=6.0, tracker=TrackerConfig(maneuver_accel_noise=1.0)))
    assert single[4.4] < speed[4.4] - 0.1, (single[4.4], speed[4.4])


def _box_points(cx, cy):
    """Laser returns on the near (left) face of a walker's box seen from the origin's side."""
    return np.column_stack([np.full(6, cx - 0.35), np.linspace(cy - 0.2, cy + 0.2, 6)])


@pytest.mark.parametrize("window", [1.0, 0.0])
def test_a_coasting_track_moves_on_at_its_displacement_over_the_window(window):
    # A walker at 1 m/s along y, 3 m ahead, whose last scans before it leaves the view show
    # the visible part lagging (0.3 m/s), then no returns with the laser turned away: the
    # track coasts from its last position at its displacement over the last second of
    # updates (the filter's own velocity with coast_window 0).
    cfg = TrackerConfig(coast_window=window)
    trk = ObstacleTracker(cfg)
    view = _front_laser(np.inf)
    t = 0.0
    for k in range(30):
        t = 0.1 * k
        trk.update(_box_points(3.0, 0.1 * k if k < 27 else 2.6 + 0.03 * (k - 26)), (0.0, 0.0), t, view)
    (followed,) = trk.confirmed()
    (f,) = trk.tracks
    away = ScanView.from_scan(math.pi, -0.75 * math.pi, view.increment, view.ranges, 10.0)
    (coasting,) = trk.update(np.zeros((0, 2)), (0.0, 0.0), t + 1.0, away)
    assert coasting.id == followed.id and coasting.unseen == pytest.approx(1.0)
    if window:
        (t1, x1, y1), (t0, x0, y0) = f.history[-1], next(h for h in f.history if h[0] >= t - 1.0 - 1e-9)
        assert t1 - t0 == pytest.approx(1.0)
        assert (coasting.vx, coasting.vy) == (pytest.approx((x1 - x0) / (t1 - t0)), pytest.approx((y1 - y0) / (t1 - t0)))
        assert 0.7 < coasting.vy < 1.0  # 0.7 s at 1 m/s, 0.3 s at 0.3 m/s (as filtered)
        assert (coasting.x, coasting.y) == (pytest.approx(x1 + coasting.vx), pytest.approx(y1 + coasting.vy))
        assert coasting.heading == pytest.approx(math.atan2(coasting.vy, coasting.vx))
    else:
        assert (coasting.vx, coasting.vy) == (pytest.approx(f.kf.x[2]), pytest.approx(f.kf.x[3]))
    # Found again where it coasted to: the same track, followed on.
    again = trk.update(_box_points(coasting.x, coasting.y + 0.1), (0.0, 0.0), t + 1.1, view)
    assert [tr.id for tr in again] == [followed.id] and again[0].unseen == 0.0
    # The history behind the window stays bounded however long a track lives.
    for k in range(300):
        trk.update(_box_points(3.0, again[0].y + 0.1 * k), (0.0, 0.0), t + 1.2 + 0.1 * k, view)
    assert max(len(f.history) for f in trk.tracks) <= 64
