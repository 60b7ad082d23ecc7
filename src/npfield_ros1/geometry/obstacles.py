"""Moving obstacles behind one time-aware geometric query interface (in the spirit of TEB's
obstacle classes): where is it at time t, and how far are points from it at time t.

Frames: every obstacle lives in the frame its owner names (normally ``map``); times are
seconds from the obstacle's stamp.
"""

import math
from dataclasses import dataclass, field, replace
from typing import List, Sequence

import numpy as np

from npfield_ros1.geometry.polygon import points_in_polygon, polygon_distances, rectangle_polygon, transform_points


@dataclass
class MovingObstacle:
    """A rectangle (a walker) in constant-velocity motion."""

    x: float  # m, centre at t = 0
    y: float
    theta: float  # rad, orientation of the length axis
    vx: float = 0.0  # m/s
    vy: float = 0.0
    length: float = 0.7  # m along theta
    width: float = 0.5  # m across
    id: int = 0
    # s since the track's last measurement (a tracker coasting it, e.g. behind the laser's
    # field of view); 0: measured now
    unseen: float = 0.0

    @property
    def speed(self) -> float:
        return math.hypot(self.vx, self.vy)

    def transformed(self, pose) -> "MovingObstacle":
        """This obstacle, given in a frame whose pose in the target frame is ``pose`` (x, y,
        yaw), in the target frame: position, heading and velocity rotated."""
        c, s = math.cos(pose[2]), math.sin(pose[2])
        gx, gy = transform_points(np.array([[self.x, self.y]]), pose)[0]
        return replace(self, x=float(gx), y=float(gy), theta=self.theta + pose[2],
                       vx=c * self.vx - s * self.vy, vy=s * self.vx + c * self.vy)

    def moved_on(self, dt: float) -> "MovingObstacle":
        """This obstacle ``dt`` seconds on: moved at its velocity, and a coasting track's
        time since its last measurement aged (a measured one stays measured)."""
        return replace(self, x=self.x + self.vx * dt, y=self.y + self.vy * dt,
                       unseen=self.unseen + dt if self.unseen > 0 else 0.0)

    @property
    def radius(self) -> float:
        """Circumscribed circle [m]."""
        return 0.5 * math.hypot(self.length, self.width)

    def pose_at(self, t) -> np.ndarray:
        """(..., 3) pose at times ``t`` (...,) [s]."""
        t = np.asarray(t, dtype=np.float64)
        return np.stack([self.x + self.vx * t, self.y + self.vy * t, np.full(t.shape, self.theta)], axis=-1)

    def distance(self, points, t: float) -> np.ndarray:
        """Euclidean distance [m] from (N, 2) points to the rectangle at time t (0 inside)."""
        px, py, th = self.pose_at(t)
        p = np.asarray(points, dtype=np.float64)
        c, s = math.cos(th), math.sin(th)
        dx, dy = p[:, 0] - px, p[:, 1] - py
        lx, ly = np.abs(c * dx + s * dy) - 0.5 * self.length, np.abs(-s * dx + c * dy) - 0.5 * self.width
        return np.hypot(np.maximum(lx, 0.0), np.maximum(ly, 0.0))

    def contains(self, points, t: float) -> np.ndarray:
        px, py, th = self.pose_at(t)
        p = np.asarray(points, dtype=np.float64)
        c, s = math.cos(th), math.sin(th)
        dx, dy = p[:, 0] - px, p[:, 1] - py
        return points_in_polygon(np.stack([c * dx + s * dy, -s * dx + c * dy], -1), rectangle_polygon(self.length, self.width))


@dataclass
class ObstacleSet:
    """Several moving obstacles; the planners' single query point for them."""

    obstacles: List[MovingObstacle] = field(default_factory=list)

    def __len__(self):
        return len(self.obstacles)

    def distance(self, points, t: float) -> np.ndarray:
        """(N,) distance [m] to the nearest obstacle at time t (+inf when there is none)."""
        p = np.asarray(points, dtype=np.float64)
        if not self.obstacles:
            return np.full(len(p), np.inf)
        return np.min([o.distance(p, t) for o in self.obstacles], axis=0)

    def nearest(self, point, m: int) -> "ObstacleSet":
        """The ``m`` obstacles nearest to ``point`` now."""
        d = [math.hypot(o.x - point[0], o.y - point[1]) for o in self.obstacles]
        return ObstacleSet([self.obstacles[i] for i in np.argsort(d)[:m]])

    def footprint_distances(self, footprints: np.ndarray, times: Sequence[float], pairs=None) -> np.ndarray:
        """(N,) distance [m] from footprint polygon n (N, K, 2), placed in this set's frame,
        to the nearest obstacle box at times[n] (0: touching; +inf without obstacles).
        All N x M polygon pairs go through one vectorised call; ``pairs`` (M, N) bool: only
        those (a caller that has bounded which pairs can matter), the others +inf."""
        fp = np.asarray(footprints, dtype=np.float64)
        if not self.obstacles:
            return np.full(len(fp), np.inf)
        return self.footprint_distances_each(fp, times, pairs).min(axis=0)

    def footprint_distances_each(self, footprints: np.ndarray, times: Sequence[float], pairs=None) -> np.ndarray:
        """(M, N): :meth:`footprint_distances` per obstacle (+inf for pairs left out)."""
        fp = np.asarray(footprints, dtype=np.float64)
        times = np.asarray(times, dtype=np.float64)
        m = len(self.obstacles)
        keep = np.ones((m, len(fp)), bool) if pairs is None else np.asarray(pairs, dtype=bool)
        j_obs, i_fp = np.nonzero(keep)  # row-major: the pairs grouped by obstacle, in order
        out = np.full((m, len(fp)), np.inf)
        if len(i_fp):
            boxes = np.concatenate([transform_points(rectangle_polygon(o.length, o.width), o.pose_at(times[keep[j]]))
                                    for j, o in enumerate(self.obstacles)])  # (pairs, 4, 2)
            out[j_obs, i_fp] = polygon_distances(fp[i_fp], boxes)
        return out

    def predicted_poses(self, times: Sequence[float]) -> np.ndarray:
        """(M, T, 3) poses at ``times``."""
        if not self.obstacles:
            return np.zeros((0, len(times), 3))
        return np.stack([o.pose_at(np.asarray(times)) for o in self.obstacles])


def covering_circles(polygon: np.ndarray, n: int = 3):
    """``n`` circles along the body x axis that cover the polygon's bounding box.

    Returns centres (n, 2) in base_link [m] and one radius [m]. Conservative for the
    Husky with the arm out (the bar is covered by the front circle's box).
    """
    xmin, ymin = polygon.min(axis=0)
    xmax, ymax = polygon.max(axis=0)
    seg = (xmax - xmin) / n
    cx = xmin + seg * (np.arange(n) + 0.5)
    cy = 0.5 * (ymin + ymax)
    r = math.hypot(0.5 * seg, 0.5 * (ymax - ymin))
    return np.column_stack([cx, np.full(n, cy)]), r
