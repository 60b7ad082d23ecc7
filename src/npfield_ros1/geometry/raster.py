"""The moving obstacle's shape and motion model, and its rasterisation into grid cells.

Shared by the offline dataset generator (which draws the obstacle into its training
frames) and the runtime inference API (which draws tracked walkers the same way), so
both live here rather than in either user.
"""

import math
from dataclasses import dataclass
from typing import Tuple

import numpy as np

from npfield_ros1.config import ConfigError
from npfield_ros1.geometry.polygon import points_in_polygon, rectangle_polygon


@dataclass
class ObstacleConfig:
    """The moving obstacle: a rectangle in straight constant-velocity motion."""

    length: float = 0.7  # m along the heading: a walking person with a bag
    width: float = 0.5  # m across
    speed: float = 0.3  # m/s: the paper's walker; the speed of obstacles given without one
    dt: float = 0.5  # s between horizon steps; matches the MPC stage length
    horizon: int = 10  # H future positions k = 1..H
    headings: int = 3  # directions per sub-map, as in the paper

    def __post_init__(self):
        for n in ("length", "width", "dt"):
            if not getattr(self, n) > 0:
                raise ConfigError("obstacle.%s must be positive" % n)
        if self.speed < 0 or not math.isfinite(self.speed):
            raise ConfigError("obstacle.speed must be a finite non-negative number")
        if self.horizon < 1 or self.headings < 1:
            raise ConfigError("obstacle.horizon and obstacle.headings must be >= 1")


def obstacle_cells(pose, obstacle: ObstacleConfig, resolution: float, shape) -> Tuple[np.ndarray, np.ndarray]:
    """Row and column indices of the grid cells whose centre is in the obstacle at ``pose``
    (x, y, heading) [m, rad, grid frame]."""
    _, rr, cc = obstacle_cells_batch([pose], obstacle, resolution, shape)
    return rr, cc


def obstacle_cells_batch(poses, obstacle: ObstacleConfig, resolution: float,
                         shape) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`obstacle_cells` for K poses at once (an obstacle over the horizon): indices
    (pose k, row, col) of every covered cell, row-major within each pose.

    One point-in-polygon call over the cells of the union of the poses' bounding boxes,
    each pose's result limited to its own box, so the cells are exactly the per-pose ones
    (the inference API renders H frames per re-plan this way).
    """
    p = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    res = resolution
    rect = rectangle_polygon(obstacle.length, obstacle.width)
    reach = 0.5 * math.hypot(obstacle.length, obstacle.width)
    h, w = shape
    box = np.array([[max(0, int(math.floor((x - reach) / res))), min(w, int(math.ceil((x + reach) / res)) + 1),
                     max(0, int(math.floor((y - reach) / res))), min(h, int(math.ceil((y + reach) / res)) + 1)]
                    for x, y, _ in p], dtype=int).reshape(-1, 4)  # (K, 4): c0, c1, r0, r1 per pose
    live = (box[:, 0] < box[:, 1]) & (box[:, 2] < box[:, 3])
    if not live.any():
        return np.zeros(0, int), np.zeros(0, int), np.zeros(0, int)
    c0, c1 = box[live, 0].min(), box[live, 1].max()
    r0, r1 = box[live, 2].min(), box[live, 3].max()
    rr, cc = np.meshgrid(np.arange(r0, r1), np.arange(c0, c1), indexing="ij")  # (R, C)
    px, py = p[:, 0, None, None], p[:, 1, None, None]  # (K, 1, 1)
    dx, dy = (cc + 0.5) * res - px, (rr + 0.5) * res - py  # (K, R, C)
    c = np.array([math.cos(t) for t in p[:, 2]])[:, None, None]  # math.cos as in the per-pose code
    s = np.array([math.sin(t) for t in p[:, 2]])[:, None, None]
    inside = points_in_polygon(np.stack([c * dx + s * dy, -s * dx + c * dy], axis=-1), rect)  # (K, R, C)
    inside &= (cc >= box[:, 0, None, None]) & (cc < box[:, 1, None, None])
    inside &= (rr >= box[:, 2, None, None]) & (rr < box[:, 3, None, None])
    kk, i, j = np.nonzero(inside)
    return kk, i + r0, j + c0
