"""A 2D laser ray-cast against the static grid and the walkers' boxes.

Written by hand because no packaged library casts rays through an occupancy grid and
moving boxes together; the grid part marches each ray in steps of half a cell (error at
most a quarter cell), the boxes are intersected exactly (slab method).
"""

import math
from dataclasses import dataclass, field
from typing import List, Sequence

import numpy as np

from npfield_ros1.config import ConfigError
from npfield_ros1.geometry import MovingObstacle


@dataclass
class LaserConfig:
    frame_id: str = "front_laser"  # the Husky description's front laser frame
    mount: List[float] = field(default_factory=lambda: [0.2206, 0.0, 0.0])  # base_link (x, y, yaw) of the laser: Husky front mount
    fov: float = 4.71238898  # rad, 270 degrees (SICK LMS1xx / Hokuyo UST-10LX)
    resolution_deg: float = 0.5  # degrees between beams: 541 beams over 270 degrees
    range_min: float = 0.05  # m
    range_max: float = 10.0  # m, a UST-10LX
    noise: float = 0.01  # m, std of Gaussian range noise (datasheet accuracy is about 0.04 m 3-sigma)
    rate: float = 10.0  # Hz

    def __post_init__(self):
        if len(self.mount) != 3 or not all(math.isfinite(v) for v in self.mount):
            raise ConfigError("laser.mount: expected finite [x, y, yaw], got %r" % (self.mount,))
        if not (0 < self.fov <= 2 * math.pi and self.resolution_deg > 0 and self.rate > 0):
            raise ConfigError("laser: fov in (0, 2 pi], resolution_deg and rate must be positive")
        if not (0 <= self.range_min < self.range_max) or self.noise < 0:
            raise ConfigError("laser: need 0 <= range_min < range_max and noise >= 0")

    @property
    def beams(self) -> int:
        return int(round(math.degrees(self.fov) / self.resolution_deg)) + 1

    @property
    def angles(self) -> np.ndarray:
        """(B,) beam angles in the laser frame [rad], counter-clockwise from angle_min."""
        return np.linspace(-0.5 * self.fov, 0.5 * self.fov, self.beams)


def cast_grid(occupied: np.ndarray, resolution: float, origin, sensor_xy, angles_map: np.ndarray,
              range_max: float) -> np.ndarray:
    """(B,) distance [m] to the first occupied cell along each ray (+inf: none within range).

    occupied: (H, W) bool, row = y; origin: map (x, y) of cell (0, 0)'s lower-left corner;
    angles_map: (B,) ray directions in the map frame. Cells outside the grid are free (the
    world ends there; a real laser sees nothing either).
    """
    step = 0.5 * resolution
    s = np.arange(step, range_max + step, step)  # (S,)
    h, w = occupied.shape
    # One gather from the grid with a free border: indices clipped onto the border read
    # free, as cells outside the grid are, without boolean masks (10x faster at 541 beams
    # x 400 samples; the simulator casts a scan inside its physics tick).
    flat = np.pad(np.asarray(occupied, dtype=bool), 1).ravel()
    # float32 cell coordinates: a sample within ~1e-5 cells of a cell edge may fall on
    # the other side (a 2.5 cm step, under the beam noise), at a fifth of float64's time.
    k = (s / resolution).astype(np.float32)  # (S,) samples in cells
    cx = np.float32((sensor_xy[0] - origin[0]) / resolution + 1.0)
    cy = np.float32((sensor_xy[1] - origin[1]) / resolution + 1.0)
    c = np.floor(cx + np.cos(angles_map).astype(np.float32)[:, None] * k).astype(np.int32)  # (B, S)
    r = np.floor(cy + np.sin(angles_map).astype(np.float32)[:, None] * k).astype(np.int32)
    np.clip(c, 0, w + 1, out=c)
    np.clip(r, 0, h + 1, out=r)
    r *= w + 2
    r += c
    hit = flat[r]  # (B, S)
    first = np.argmax(hit, axis=1)
    out = np.where(hit[np.arange(len(first)), first], s[first] - 0.5 * step, np.inf)
    return np.where(out <= range_max, out, np.inf)


def cast_boxes(obstacles: Sequence[MovingObstacle], t: float, sensor_xy, angles_map: np.ndarray) -> np.ndarray:
    """(B,) distance [m] to the nearest box along each ray (+inf: none)."""
    best = np.full(len(angles_map), np.inf)
    dx, dy = np.cos(angles_map), np.sin(angles_map)
    for o in obstacles:
        ox, oy, th = o.pose_at(t)
        c, s = math.cos(th), math.sin(th)
        # Ray origin and direction in the box frame.
        rx, ry = c * (sensor_xy[0] - ox) + s * (sensor_xy[1] - oy), -s * (sensor_xy[0] - ox) + c * (sensor_xy[1] - oy)
        ux, uy = c * dx + s * dy, -s * dx + c * dy
        hl, hw = 0.5 * o.length, 0.5 * o.width
        with np.errstate(divide="ignore", invalid="ignore"):
            tx1, tx2 = (-hl - rx) / ux, (hl - rx) / ux
            ty1, ty2 = (-hw - ry) / uy, (hw - ry) / uy
        # A ray parallel to a slab is inside it for all t or for none.
        tx1 = np.where(ux == 0, np.where(abs(rx) <= hl, -np.inf, np.inf), tx1)
        tx2 = np.where(ux == 0, np.where(abs(rx) <= hl, np.inf, -np.inf), tx2)
        ty1 = np.where(uy == 0, np.where(abs(ry) <= hw, -np.inf, np.inf), ty1)
        ty2 = np.where(uy == 0, np.where(abs(ry) <= hw, np.inf, -np.inf), ty2)
        t_near = np.maximum(np.minimum(tx1, tx2), np.minimum(ty1, ty2))
        t_far = np.minimum(np.maximum(tx1, tx2), np.maximum(ty1, ty2))
        ok = (t_far >= np.maximum(t_near, 0.0))
        d = np.where(ok, np.maximum(t_near, 0.0), np.inf)
        best = np.minimum(best, d)
    return best


def scan(cfg: LaserConfig, occupied: np.ndarray, resolution: float, origin, robot_pose, obstacles, t: float,
         rng: np.random.Generator) -> np.ndarray:
    """(B,) ranges [m] as sensor_msgs/LaserScan carries them: +inf where nothing is hit
    within range_max (REP 117), noisy returns clipped to [range_min, range_max]."""
    x, y, th = robot_pose
    mx, my, myaw = cfg.mount
    sx, sy = x + math.cos(th) * mx - math.sin(th) * my, y + math.sin(th) * mx + math.cos(th) * my
    ang = cfg.angles + th + myaw
    d = np.minimum(cast_grid(occupied, resolution, origin, (sx, sy), ang, cfg.range_max),
                   cast_boxes(obstacles, t, (sx, sy), ang))
    hit = np.isfinite(d) & (d <= cfg.range_max)
    noisy = d + (rng.normal(0.0, cfg.noise, d.shape) if cfg.noise > 0 else 0.0)
    return np.where(hit, np.clip(noisy, cfg.range_min, cfg.range_max), np.inf)
