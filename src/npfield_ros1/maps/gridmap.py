"""The GridMap container and resampling between resolutions."""

import math
from dataclasses import dataclass, field
from typing import Tuple

import cv2
import numpy as np

from npfield_ros1.maps.errors import MapError

FREE, OCCUPIED, UNKNOWN = 0, 100, -1


@dataclass
class GridMap:
    """An occupancy grid in the ``map`` frame."""

    data: np.ndarray  # (H, W) int8, 0..100 or -1; row = y (upwards), col = x
    resolution: float  # metres per cell
    origin: Tuple[float, float] = (0.0, 0.0)  # map-frame (x, y) of the lower-left corner of cell (0, 0) [m]
    name: str = "map"
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        self.data = np.asarray(self.data)
        if self.data.ndim != 2 or self.data.size == 0:
            raise MapError("%s: map data must be a non-empty 2-D array, got shape %s" % (self.name, self.data.shape))
        if not (math.isfinite(self.resolution) and self.resolution > 0):
            raise MapError("%s: resolution must be positive, got %r" % (self.name, self.resolution))
        self.data = self.data.astype(np.int8, copy=False)

    @property
    def shape(self):
        return self.data.shape

    def occupied(self, unknown_is_occupied: bool = True) -> np.ndarray:
        occ = self.data >= 50
        return occ | (self.data < 0) if unknown_is_occupied else occ

    def has_free_space(self) -> bool:
        return bool(np.any((self.data >= 0) & (self.data < 50)))


def crop_cells(gmap: GridMap, r0: int, c0: int, rows: int, cols: int, fill: int = OCCUPIED) -> GridMap:
    """The ``rows`` x ``cols`` window whose lower-left cell is (r0, c0) of ``gmap``; cells
    outside the map get ``fill`` (occupied: a planner must not drive where it cannot see)."""
    out = np.full((rows, cols), fill, dtype=np.int8)
    h, w = gmap.shape
    rs, re, cs, ce = max(0, r0), min(h, r0 + rows), max(0, c0), min(w, c0 + cols)
    if rs < re and cs < ce:
        out[rs - r0:re - r0, cs - c0:ce - c0] = gmap.data[rs:re, cs:ce]
    res = gmap.resolution
    return GridMap(out, res, (gmap.origin[0] + c0 * res, gmap.origin[1] + r0 * res), gmap.name)


# The most cells a resample may produce: 10^8 (a 1 km x 1 km map at 0.1 m, 100 MB as int8),
# so that a wrong resolution in a map file is an error, not gigabytes of memory.
MAX_CELLS = 100_000_000


def resample(gmap: GridMap, resolution: float, max_cells: int = MAX_CELLS) -> GridMap:
    """Resample to ``resolution`` keeping the metric extent; a result of more than
    ``max_cells`` cells is refused (MapError naming the map).

    Downsampling is conservative: a target cell is occupied if any source cell under it
    is, else unknown if any is unknown, else free (OpenCV's area interpolation of the
    indicator images gives the "any" test for arbitrary, non-integer ratios).
    """
    if not (math.isfinite(resolution) and resolution > 0):
        raise MapError("%s: target resolution must be positive, got %r" % (gmap.name, resolution))
    h, w = gmap.shape
    th = max(1, int(round(h * gmap.resolution / resolution)))
    tw = max(1, int(round(w * gmap.resolution / resolution)))
    if th * tw > max_cells:
        raise MapError("%s: resampling %d x %d cells at %g m to %g m gives %d x %d cells, over the limit of %d "
                       "(check the source's resolution)" % (gmap.name, h, w, gmap.resolution, resolution, th, tw,
                                                              max_cells))
    if abs(gmap.resolution - resolution) < 1e-12:
        return gmap
    occ = (gmap.data >= 50).astype(np.float32)
    unk = (gmap.data < 0).astype(np.float32)
    interp = cv2.INTER_AREA if resolution > gmap.resolution else cv2.INTER_NEAREST
    occ_r = cv2.resize(occ, (tw, th), interpolation=interp) > 1e-6
    unk_r = cv2.resize(unk, (tw, th), interpolation=interp) > 1e-6
    data = np.full((th, tw), FREE, dtype=np.int8)
    data[unk_r] = UNKNOWN
    data[occ_r] = OCCUPIED
    return GridMap(data, resolution, gmap.origin, gmap.name, dict(gmap.meta, resampled_from=gmap.resolution))
