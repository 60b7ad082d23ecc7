"""What the simulated SLAM back-ends publish: the global occupancy grids of Cartographer and
RTAB-Map, and RTAB-Map's local rolling grid built from the laser.

The global maps are those of a prior mapping run of the static world (the usual fleet
deployment: map once, then localise in it), so walkers never leave trails in them; the
local grid is built from the latest scan and shows the walkers where they are.

Value conventions (nav_msgs/OccupancyGrid):
* Cartographer: ``round(100 p)`` with p the cell's occupancy probability, -1 where the
  mapping run never observed the cell (cartographer_occupancy_grid_node writes the
  probability grid this way). Free cells have p in [0.1, 0.25], occupied in [0.75, 0.97]
  (the range of Cartographer's probability clamps); the spread is seeded noise.
* RTAB-Map: ternary 0 / 100 / -1.
"""

import math
from dataclasses import dataclass

import cv2
import numpy as np

from npfield_ros1.config import ConfigError
from npfield_ros1.maps import GridMap, resample
from npfield_ros1.potential import occupancy_mask


@dataclass
class GlobalMapConfig:
    resolution: float = 0.05  # m/cell: Cartographer's and RTAB-Map's default cell size
    observed_band: float = 0.3  # m of wall surface the mapping run saw from the free space
    seed: int = 2

    def __post_init__(self):
        if not (self.resolution > 0 and self.observed_band >= 0):
            raise ConfigError("global map: resolution must be positive and observed_band >= 0")


@dataclass
class LocalGridConfig:
    size: float = 8.0  # m, side of the rolling window centred on the laser: the MPC window (5 m) plus margin
    resolution: float = 0.05  # m/cell (RTAB-Map Grid/CellSize)
    rate: float = 5.0  # Hz

    def __post_init__(self):
        if not (self.size > 0 and self.resolution > 0 and self.rate > 0):
            raise ConfigError("local grid: size, resolution and rate must be positive")


def _observed(occ: np.ndarray, band_cells: int) -> np.ndarray:
    free = (~occ).astype(np.uint8)
    if band_cells <= 0:
        return free.astype(bool)
    k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * band_cells + 1, 2 * band_cells + 1))
    return cv2.dilate(free, k).astype(bool)


def survey(world: GridMap, cfg: GlobalMapConfig):
    """(occupied, observed) bool masks of the world at ``cfg.resolution``, plus the grid."""
    g = resample(world, cfg.resolution) if abs(world.resolution - cfg.resolution) > 1e-12 else world
    occ = occupancy_mask(g.data)
    observed = _observed(occ, int(round(cfg.observed_band / cfg.resolution)))
    return occ, observed, g


def cartographer_grid(world: GridMap, cfg: GlobalMapConfig) -> GridMap:
    occ, observed, g = survey(world, cfg)
    u = np.random.default_rng(cfg.seed).random(occ.shape)
    p = np.where(occ, 0.75 + 0.22 * u, 0.10 + 0.15 * u)
    data = np.where(observed, np.rint(100.0 * p), -1).astype(np.int8)
    return GridMap(data, g.resolution, g.origin, "cartographer")


def rtabmap_grid(world: GridMap, cfg: GlobalMapConfig) -> GridMap:
    occ, observed, g = survey(world, cfg)
    data = np.where(observed, np.where(occ, 100, 0), -1).astype(np.int8)
    return GridMap(data, g.resolution, g.origin, "rtabmap")


def local_grid(cfg: LocalGridConfig, laser_pose, angles_laser: np.ndarray, ranges: np.ndarray,
               range_max: float) -> GridMap:
    """A window of ``cfg.size`` around the laser, in the map frame, from one scan.

    Cells a beam passes are free (0), cells a beam ends in occupied (100), the rest -1.
    Beams without a return clear out to range_max. The window's origin snaps to the cell
    grid so consecutive windows line up.
    """
    res = cfg.resolution
    n = int(round(cfg.size / res))
    x, y, th = laser_pose
    ox = math.floor((x - 0.5 * cfg.size) / res) * res
    oy = math.floor((y - 0.5 * cfg.size) / res) * res
    data = np.full((n, n), -1, np.int8)
    ranges = np.asarray(ranges, dtype=float)
    valid = ~np.isnan(ranges)
    hit = valid & np.isfinite(ranges)
    reach = np.where(hit, ranges, range_max)
    ang = angles_laser + th
    s = np.arange(0.0, cfg.size * 0.75, 0.5 * res)  # (S,) enough to leave the window
    along = s[None, :] < reach[:, None]  # (B, S)
    px = x + np.cos(ang)[:, None] * s
    py = y + np.sin(ang)[:, None] * s
    c = np.floor((px - ox) / res).astype(np.int64)
    r = np.floor((py - oy) / res).astype(np.int64)
    inside = (r >= 0) & (r < n) & (c >= 0) & (c < n) & along & valid[:, None]
    data[r[inside], c[inside]] = 0
    ex, ey = x + np.cos(ang) * reach, y + np.sin(ang) * reach
    ec, er = np.floor((ex - ox) / res).astype(np.int64), np.floor((ey - oy) / res).astype(np.int64)
    ok = hit & (er >= 0) & (er < n) & (ec >= 0) & (ec < n)
    data[er[ok], ec[ok]] = 100
    return GridMap(data, res, (ox, oy), "rtabmap_local")
