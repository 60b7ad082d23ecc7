"""Multi-target tracker for walkers seen by a 2D laser.

Pipeline per scan (all positions in the map frame [m], times [s]):

1. Drop points within ``static_margin`` of a static cell of the map (the map explains them).
2. Cluster the rest (points closer than ``cluster_distance`` join, via a k-d tree and
   connected components); keep clusters of at least ``min_points`` and at most
   ``max_cluster_size`` across.
3. A laser sees only the near faces of a box, so a cluster's centroid lies in front of the
   box centre; the centre is recovered from the box model (the track's heading and the
   configured length x width).
4. An interacting-multiple-model filter per track (filterpy's IMM of two constant-velocity
   Kalman filters: a steady walker and one that starts, stops or turns), predicted to the scan time;
   clusters assigned to tracks by ``scipy.optimize.linear_sum_assignment`` on distance
   with a gate; a cluster that covers two tracks (a crossing) is split between them.
5. Unassigned clusters start tentative tracks, confirmed after ``confirm_hits`` updates;
   tracks without an update for ``max_coast`` seconds are deleted, unless the scan could
   not have seen them (behind the laser's field of view, beyond its range or in another
   object's shadow, given as a :class:`ScanView`): a walker that passes behind the robot
   still exists, so those coast up to ``max_coast_unseen``. A coasting track moves on at
   its displacement over its last ``coast_window`` of updates.
"""

import math
from collections import deque
from dataclasses import dataclass
from typing import List, Optional

import cv2
import numpy as np
from filterpy.common import Q_discrete_white_noise
from filterpy.kalman import IMMEstimator, KalmanFilter
from scipy.optimize import linear_sum_assignment
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from npfield_ros1.config import ConfigError
from npfield_ros1.maps import GridMap
from npfield_ros1.tracking.errors import TrackingError


@dataclass
class TrackerConfig:
    static_margin: float = 0.2  # m: points this close to a static cell belong to the map (laser noise + map cell + localisation error)
    occupied_threshold: int = 65  # map value counted as static (map_server's occupied_thresh 0.65)
    unknown_is_static: bool = True  # returns from never-mapped space are not walkers (clutter outside the map)
    cluster_distance: float = 0.25  # m between neighbouring points of one object (beams 0.5 deg apart at 10 m are 0.09 m apart)
    min_points: int = 3  # fewer returns are noise
    max_cluster_size: float = 1.6  # m across; larger clusters are unmapped structure (two walkers side by side still fit)
    length: float = 0.7  # m, box of a walker along its heading (the simulator's default walker)
    width: float = 0.5  # m across
    gate: float = 0.8  # m between a track's prediction and a cluster centre: one walker moves < 0.2 m per scan
    accel_noise: float = 1.0  # m/s^2 std of the white-acceleration noise of the steady model (a standing walker keeps still)
    # m/s^2 of the manoeuvring model: a walker that sets off at 1.2 m/s breaks the steady model
    # at once, which alone takes ~0.5 s to follow it; the IMM weighs both models by how well
    # each explains the scans and follows a start in about two scans.
    maneuver_accel_noise: float = 8.0
    model_switch: float = 0.1  # probability per scan of changing between steady and manoeuvring
    measurement_noise: float = 0.05  # m std of a cluster centre
    initial_speed_std: float = 1.0  # m/s: a new track may move at walking speed in any direction
    confirm_hits: int = 3  # updates before a track is published
    max_coast: float = 1.5  # s without an update before a track is dropped (covers a crossing's occlusion)
    # s a confirmed track the scans could not see (out of view, out of range, shadowed) is
    # kept: a walker passing behind a front laser is out of view for a few seconds
    max_coast_unseen: float = 4.0
    gate_growth: float = 0.5  # m/s: a coasting track's gate widens by this per second unseen
    # s of updates whose displacement is a coasting track's velocity (0: the filter's): the
    # last scans before a walker leaves the view are often cut by the view's edge or a
    # shadow, and the filter's velocity follows their sliding centroids
    coast_window: float = 1.0
    min_heading_speed: float = 0.15  # m/s; slower tracks keep their last heading

    def __post_init__(self):
        pos = ("static_margin", "cluster_distance", "max_cluster_size", "length", "width", "gate", "accel_noise",
               "measurement_noise", "initial_speed_std", "max_coast", "max_coast_unseen", "maneuver_accel_noise")
        for name in pos:
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ConfigError("tracker.%s must be positive, got %r" % (name, v))
        if not (math.isfinite(self.coast_window) and self.coast_window >= 0):
            raise ConfigError("tracker.coast_window must be >= 0, got %r" % self.coast_window)
        if not 0.0 < self.model_switch < 0.5:
            raise ConfigError("tracker.model_switch must lie in (0, 0.5), got %r" % self.model_switch)
        if self.min_points < 1 or self.confirm_hits < 1 or not 0 <= self.occupied_threshold <= 100:
            raise ConfigError("tracker: min_points and confirm_hits >= 1, occupied_threshold in 0..100")


@dataclass(frozen=True)
class ScanView:
    """What one laser scan could see, in the map frame: for telling a track that was missed
    (seen nowhere where it should be) from one the scan could not see."""

    first: float  # rad, map-frame direction of the first beam (sensor yaw + angle_min)
    increment: float  # rad between beams (> 0)
    ranges: np.ndarray  # (N,) m per beam; non-finite: no return (free up to range_max)
    range_max: float  # m

    @classmethod
    def from_scan(cls, sensor_yaw: float, angle_min: float, increment: float, ranges, range_max: float):
        r = np.asarray(ranges, dtype=float)
        if increment < 0:  # a scan turning clockwise: the same beams anticlockwise
            return cls(sensor_yaw + angle_min + increment * (len(r) - 1), -increment, r[::-1].copy(), range_max)
        return cls(sensor_yaw + angle_min, increment, r, range_max)

    def sees(self, sensor_xy, xy, radius: float) -> bool:
        """Whether a box of ``radius`` at ``xy`` would have given returns: inside the field
        of view and range, and some beam across it reaching it (not all cut short)."""
        dx, dy = xy[0] - sensor_xy[0], xy[1] - sensor_xy[1]
        dist = math.hypot(dx, dy)
        if dist - radius > self.range_max or not self.increment > 0 or len(self.ranges) == 0:
            return False
        if dist <= radius:
            return True  # at the sensor: nothing could hide it
        half = math.asin(min(1.0, radius / dist))
        rel = (math.atan2(dy, dx) - self.first) % (2 * math.pi)  # [0, 2 pi) from the first beam
        lo = int(math.ceil((rel - half) / self.increment))
        hi = int(math.floor((rel + half) / self.increment))
        lo, hi = max(lo, 0), min(hi, len(self.ranges) - 1)
        if lo > hi:
            return False  # behind the field of view
        beams = self.ranges[lo:hi + 1]
        # A beam that ends beyond the box's near side (or has no return) passed where it is.
        return bool(np.any(~np.isfinite(beams) | (beams >= dist - radius - 0.1)))


@dataclass
class Track:
    id: int
    x: float  # m, box centre, map frame
    y: float
    vx: float  # m/s
    vy: float
    heading: float  # rad, of the length axis
    length: float
    width: float
    covariance: np.ndarray  # (4, 4) of (x, y, vx, vy)
    hits: int
    age: float  # s since birth
    confirmed: bool
    unseen: float = 0.0  # s since its last measurement (coasting)

    @property
    def speed(self) -> float:
        return math.hypot(self.vx, self.vy)

    @property
    def velocity_std(self) -> float:
        """m/s, the velocity estimate's std per axis (the mean of the two variances): small
        for a walker followed scan by scan, growing while it coasts unseen."""
        return math.sqrt(max(0.0, 0.5 * float(self.covariance[2, 2] + self.covariance[3, 3])))


def visible_offset(length: float, width: float, heading: float, view: np.ndarray) -> np.ndarray:
    """(2,) expected centroid of the laser points on a box, relative to its centre, in the
    map frame, for a box seen along the unit direction ``view`` (sensor to box).

    The beams land uniformly across the box's projected width, so each visible face
    contributes its midpoint weighted by its length times |cos| of its incidence.
    """
    c, s = math.cos(heading), math.sin(heading)
    d = np.array([c * view[0] + s * view[1], -s * view[0] + c * view[1]])  # view in the box frame
    hl, hw = 0.5 * length, 0.5 * width
    faces = ((np.array([1.0, 0.0]), np.array([hl, 0.0]), width), (np.array([-1.0, 0.0]), np.array([-hl, 0.0]), width),
             (np.array([0.0, 1.0]), np.array([0.0, hw]), length), (np.array([0.0, -1.0]), np.array([0.0, -hw]), length))
    num, den = np.zeros(2), 0.0
    for n, mid, ln in faces:
        cos_in = float(n @ d)
        if cos_in < 0:
            w = ln * -cos_in
            num += w * mid
            den += w
    off = num / den if den > 0 else np.zeros(2)
    return np.array([c * off[0] - s * off[1], s * off[0] + c * off[1]])


def _velocity_heading(vx: float, vy: float, cfg: TrackerConfig) -> Optional[float]:
    """The heading of a velocity, or None for one slower than ``min_heading_speed`` (its
    direction is noise: the track keeps its last heading)."""
    return math.atan2(vy, vx) if math.hypot(vx, vy) >= cfg.min_heading_speed else None


class _Filter:
    """One track: an IMM over a steady and a manoeuvring constant-velocity model of
    (x, y, vx, vy); ``kf.x`` and ``kf.P`` are the models' combined estimate."""

    def __init__(self, track_id: int, xy, t: float, cfg: TrackerConfig, heading: float):
        models = []
        for _ in range(2):
            kf = KalmanFilter(dim_x=4, dim_z=2)
            kf.x = np.array([xy[0], xy[1], 0.0, 0.0])
            kf.P = np.diag([cfg.measurement_noise ** 2 * 4, cfg.measurement_noise ** 2 * 4,
                            cfg.initial_speed_std ** 2, cfg.initial_speed_std ** 2])
            kf.H = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]])
            kf.R = np.eye(2) * cfg.measurement_noise ** 2
            models.append(kf)
        p = cfg.model_switch
        self.kf = IMMEstimator(models, np.array([0.9, 0.1]), np.array([[1.0 - p, p], [p, 1.0 - p]]))
        self.id, self.born, self.t, self.last_update = track_id, t, t, t
        self.hits = 1
        self.heading = heading
        self.heading_known = False
        # (t, x, y) of the filtered position after each update, for the coasting velocity;
        # bounded: a second of a 40 Hz laser fits
        self.history = deque([(t, float(xy[0]), float(xy[1]))], maxlen=64)
        self.missed = False  # a scan since its last update did not update it (it coasts)

    def predict(self, t: float, cfg: TrackerConfig):
        dt = t - self.t
        if dt <= 0:
            return
        F = np.array([[1.0, 0, dt, 0], [0, 1.0, 0, dt], [0, 0, 1.0, 0], [0, 0, 0, 1.0]])
        for kf, accel in zip(self.kf.filters, (cfg.accel_noise, cfg.maneuver_accel_noise)):
            kf.F = F
            # State order (x, y, vx, vy): derivatives grouped, not dimensions.
            kf.Q = Q_discrete_white_noise(dim=2, dt=dt, var=accel ** 2, block_size=2, order_by_dim=False)
        self.kf.predict()
        self.t = t

    def update(self, xy, t: float, cfg: TrackerConfig, R=None):
        z = np.asarray(xy, dtype=float)
        if self.missed:
            # Found again after coasting: the models go on from where the track was shown
            # to be (its coasting state), not from their own drifted predictions.
            s = self.state(cfg)
            for kf in self.kf.filters:
                kf.x = s.copy()
            self.missed = False
        default = np.eye(2) * cfg.measurement_noise ** 2
        for kf in self.kf.filters:  # the IMM's update takes no R of its own
            kf.R = default if R is None else R
        self.kf.update(z)
        self.hits += 1
        self.last_update = t
        self.history.append((t, float(self.kf.x[0]), float(self.kf.x[1])))
        heading = _velocity_heading(self.kf.x[2], self.kf.x[3], cfg)
        if heading is not None:
            self.heading, self.heading_known = heading, True

    def state(self, cfg: TrackerConfig) -> np.ndarray:
        """(4,) x, y, vx, vy now: the filter's while it is updated; while it coasts, the
        position it had at its last update moved on at its displacement over the
        ``coast_window`` before (the filter's velocity when that window spans < 0.3 s)."""
        if not self.missed or cfg.coast_window <= 0:
            return self.kf.x.copy()
        t1, x1, y1 = self.history[-1]
        # (a microsecond of slack: the window's first update lies exactly coast_window back)
        t0, x0, y0 = next((h for h in self.history if h[0] >= t1 - cfg.coast_window - 1e-6), self.history[-1])
        if t1 - t0 < 0.3:
            return self.kf.x.copy()
        vx, vy = (x1 - x0) / (t1 - t0), (y1 - y0) / (t1 - t0)
        dt = self.t - t1
        return np.array([x1 + vx * dt, y1 + vy * dt, vx, vy])


class ObstacleTracker:
    def __init__(self, cfg: TrackerConfig):
        self.cfg = cfg
        self.tracks: List[_Filter] = []
        self._next_id = 1
        self._static_dist = None  # (H, W) float32 m from each cell to the nearest static cell
        self._static_grid: Optional[GridMap] = None
        self.t = None
        # Mean centroid offset along the view direction over all headings: for tracks
        # whose heading is not yet known.
        hs = np.linspace(0, math.pi, 18, endpoint=False)
        view = np.array([1.0, 0.0])
        self._unknown_depth = float(np.mean([visible_offset(cfg.length, cfg.width, h, view) @ -view for h in hs]))

    def reset(self) -> None:
        """Forget the tracks and the clock (a rosbag loop, a restarted simulator); the
        static map stays: it is latched once and may not come again."""
        self.tracks, self.t = [], None

    # -- inputs -------------------------------------------------------------------------
    def set_static_map(self, grid: GridMap) -> None:
        """The map whose cells explain laser returns (re-set whenever a new map arrives).
        A map too coarse to explain any return is refused (TrackingError) and the previous
        one kept: a return counts as static within ``static_margin`` of a static cell's
        centre plus half a cell, so with cells over twice the margin even returns inside an
        occupied cell would be walkers (a map at a wrong resolution tracked its own walls)."""
        if grid.resolution >= 2.0 * self.cfg.static_margin:
            raise TrackingError("tracker: static map %r has %g m cells, not finer than twice static_margin (%g m): "
                                "it could not explain the laser's returns" % (grid.name, grid.resolution,
                                                                              2.0 * self.cfg.static_margin))
        data = grid.data
        static = data >= self.cfg.occupied_threshold
        if self.cfg.unknown_is_static:
            static |= data < 0
        if not static.any():
            dist = np.full(data.shape, np.inf, np.float32)
        else:
            dist = cv2.distanceTransform((~static).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
            dist = dist.astype(np.float32) * grid.resolution
        self._static_dist, self._static_grid = dist, grid

    @property
    def has_map(self) -> bool:
        return self._static_grid is not None

    def dynamic_points(self, points: np.ndarray) -> np.ndarray:
        """(N, 2) map points -> the (M, 2) ones the static map does not explain."""
        if self._static_grid is None or len(points) == 0:
            return points
        g = self._static_grid
        c = np.floor((points[:, 0] - g.origin[0]) / g.resolution).astype(np.int64)
        r = np.floor((points[:, 1] - g.origin[1]) / g.resolution).astype(np.int64)
        h, w = self._static_dist.shape
        inside = (r >= 0) & (r < h) & (c >= 0) & (c < w)
        # Half a cell: the distance is between cell centres, the point anywhere in its cell.
        d = np.full(len(points), np.inf if not self.cfg.unknown_is_static else -1.0)
        d[inside] = self._static_dist[r[inside], c[inside]] + 0.5 * g.resolution
        return points[d > self.cfg.static_margin]

    def clusters(self, points: np.ndarray) -> List[np.ndarray]:
        cfg = self.cfg
        if len(points) < cfg.min_points:
            return []
        pairs = cKDTree(points).query_pairs(cfg.cluster_distance, output_type="ndarray")
        n = len(points)
        adj = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n)) if len(pairs) else coo_matrix((n, n))
        k, labels = connected_components(adj, directed=False)
        out = []
        for i in range(k):
            pts = points[labels == i]
            if len(pts) < cfg.min_points:
                continue
            span = float(np.max(np.ptp(pts, axis=0))) if len(pts) > 1 else 0.0
            if span > cfg.max_cluster_size:
                continue
            out.append(pts)
        return out

    # -- the cycle ----------------------------------------------------------------------
    @staticmethod
    def _view(pts: np.ndarray, sensor_xy):
        """Cluster centroid (2,) and the unit direction (2,) from the sensor to it."""
        centroid = pts.mean(axis=0)
        view = centroid - np.asarray(sensor_xy, dtype=float)
        return centroid, view / max(1e-9, float(np.hypot(*view)))

    def _centre(self, pts: np.ndarray, sensor_xy, heading: Optional[float]) -> np.ndarray:
        centroid, view = self._view(pts, sensor_xy)
        if heading is None:
            return centroid + self._unknown_depth * view
        return centroid - visible_offset(self.cfg.length, self.cfg.width, heading, view)

    def _noise(self, pts: np.ndarray, sensor_xy, heading: float) -> np.ndarray:
        """(2, 2) measurement covariance: inflated when the cluster is narrower than the box
        would look (partly occluded, or cut by the field of view), since its centroid then
        slides along the visible face."""
        cfg = self.cfg
        _, view = self._view(pts, sensor_xy)
        a = heading - math.atan2(view[1], view[0])
        expected = cfg.length * abs(math.sin(a)) + cfg.width * abs(math.cos(a))
        across = np.array([-view[1], view[0]])
        seen = float(np.ptp(pts @ across))
        ratio = min(1.0, seen / max(1e-6, expected))
        return np.eye(2) * (cfg.measurement_noise / max(ratio, 0.1) ** 2) ** 2

    def _split_merged(self, clusters, preds):
        """A cluster that holds the predictions of two or more tracks (walkers passing close)
        is divided among them by nearest prediction."""
        cfg = self.cfg
        if len(preds) < 2:
            return clusters
        out = []
        for pts in clusters:
            span = float(np.max(np.ptp(pts, axis=0)))
            centre = pts.mean(axis=0)
            near = [i for i, p in enumerate(preds) if np.hypot(*(p - centre)) < 0.5 * span + 0.5 * cfg.length]
            if len(near) < 2 or span < max(cfg.length, cfg.width) + 0.15:
                out.append(pts)
                continue
            d = np.stack([np.hypot(*(pts - preds[i]).T) for i in near])  # (T, P)
            owner = np.argmin(d, axis=0)
            for j in range(len(near)):
                part = pts[owner == j]
                if len(part) >= cfg.min_points:
                    out.append(part)
        return out

    def update(self, points: np.ndarray, sensor_xy, t: float, view: Optional[ScanView] = None) -> List[Track]:
        """One scan: (N, 2) map-frame points at time t, the laser's map position and, where
        known, what the scan could see (tracks it could not see coast longer); returns the
        confirmed tracks."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        if not np.all(np.isfinite(points)) or not np.all(np.isfinite(sensor_xy)) or not math.isfinite(t):
            raise TrackingError("tracker: points, sensor position and time must be finite")
        if self.t is not None and t < self.t - 1e-6:
            raise TrackingError("tracker: time went backwards (%.3f after %.3f): reset the tracker" % (t, self.t))
        cfg = self.cfg
        self.t = t
        for trk in self.tracks:
            trk.predict(t, cfg)
        preds = [trk.state(cfg)[:2] for trk in self.tracks]
        clusters = self._split_merged(self.clusters(self.dynamic_points(points)), preds)
        rough = [self._centre(c, sensor_xy, None) for c in clusters]
        matched_tracks, matched_clusters = set(), set()
        if self.tracks and clusters:
            cost = np.array([[np.hypot(*(p - r)) for r in rough] for p in preds])  # (T, C)
            gate = np.array([cfg.gate + cfg.gate_growth * (t - trk.last_update) for trk in self.tracks])[:, None]
            rows, cols = linear_sum_assignment(np.where(cost <= gate, cost, 1e6))
            for i, j in zip(rows, cols):
                if cost[i, j] <= gate[i, 0]:
                    trk = self.tracks[i]
                    heading = trk.heading if trk.heading_known else None
                    R = self._noise(clusters[j], sensor_xy, trk.heading) if trk.heading_known else None
                    trk.update(self._centre(clusters[j], sensor_xy, heading), t, cfg, R)
                    matched_tracks.add(i)
                    matched_clusters.add(j)
        # Confirmed tracks coast through occlusions; a tentative one that misses was noise.
        radius = 0.5 * min(cfg.length, cfg.width)
        keep = []
        for i, trk in enumerate(self.tracks):
            if i not in matched_tracks:
                trk.missed = True
            unseen = t - trk.last_update
            if trk.last_update != t and trk.hits < cfg.confirm_hits:
                continue
            if unseen > cfg.max_coast and (unseen > cfg.max_coast_unseen or view is None
                                           or view.sees(sensor_xy, trk.state(cfg)[:2], radius)):
                continue
            keep.append(trk)
        self.tracks = keep
        for j, c in enumerate(clusters):
            if j not in matched_clusters:
                heading = math.atan2(rough[j][1] - sensor_xy[1], rough[j][0] - sensor_xy[0]) + 0.5 * math.pi
                self.tracks.append(_Filter(self._next_id, rough[j], t, cfg, heading))
                self._next_id += 1
        return self.confirmed()

    def confirmed(self) -> List[Track]:
        out = []
        for trk in self.tracks:
            if trk.hits < self.cfg.confirm_hits:
                continue
            x, y, vx, vy = (float(v) for v in trk.state(self.cfg))
            heading = _velocity_heading(vx, vy, self.cfg)
            heading = trk.heading if heading is None else heading
            out.append(Track(trk.id, x, y, vx, vy, heading, self.cfg.length, self.cfg.width, trk.kf.P.copy(),
                             trk.hits, trk.t - trk.born, True, trk.t - trk.last_update))
        return out
