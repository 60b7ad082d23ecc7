"""Exact reference potentials and their fast vectorised evaluation.

Frames: ``grid[row, col]`` with row = y and col = x (as ``nav_msgs/OccupancyGrid``);
cell (r, c) has its centre at ``((c + 0.5) * res, (r + 0.5) * res)`` in the grid frame.

Why a hand-written fast path: the footprint potential is ``J(min SDF over covered
cells)`` because ``J`` is strictly decreasing. At poses on cell centres the set of covered
cell offsets depends only on the heading, so for a fixed heading the whole field is one
grey-scale erosion of the SDF with that heading's footprint kernel (OpenCV's ``erode``
ignores cells outside the image, which is exactly "only cells of the grid count").
"""

import math
from dataclasses import dataclass

import cv2
import numpy as np

from npfield_ros1.config import ConfigError
from npfield_ros1.geometry import points_in_polygon, validate_polygon, validate_pose
from npfield_ros1.potential.errors import PotentialError

_FLT_MAX = float(np.finfo(np.float32).max)


@dataclass(frozen=True)
class PotentialConfig:
    """Parameters of the reference potential."""

    w1: float = 1.0 / math.pi  # scales J into (0, 1)
    w2: float = 0.5  # slope in 1/cells: J falls to ~0.1 about 6 cells (0.6 m) from a wall
    unknown_is_occupied: bool = True  # never-observed cells are treated as obstacles (safe default)
    occupied_threshold: int = 50  # nav_msgs/OccupancyGrid convention: >= 50 is occupied

    def __post_init__(self):
        for name in ("w1", "w2"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError("potential.%s must be a positive finite number, got %r" % (name, v))
        if not 0 < self.occupied_threshold <= 100:
            raise ConfigError("potential.occupied_threshold must lie in (0, 100], got %r" % self.occupied_threshold)


def occupancy_mask(grid: np.ndarray, unknown_is_occupied: bool = True, threshold: int = 50) -> np.ndarray:
    """(H, W) bool: occupied where value >= threshold, or value < 0 if unknown counts as occupied."""
    g = np.asarray(grid)
    if g.ndim != 2 or g.size == 0:
        raise PotentialError("grid must be a non-empty 2-D array, got shape %s" % (g.shape,))
    if g.dtype == np.bool_:
        return g.copy()
    occ = g >= threshold
    if unknown_is_occupied:
        occ |= g < 0
    return occ


def sdf_cells(occupied: np.ndarray, edge_occupied: bool = False) -> np.ndarray:
    """Signed distance field in cells, (H, W) float32, from an occupancy mask (H, W) bool.
    ``edge_occupied``: what lies past the array's border counts as occupied (the unknown
    beyond a map's edge), so distances also stop at the border."""
    occ = np.asarray(occupied, dtype=bool)
    if occ.ndim != 2 or occ.size == 0:
        raise PotentialError("occupancy mask must be a non-empty 2-D array, got shape %s" % (occ.shape,))
    if edge_occupied:
        return sdf_cells(np.pad(occ, 1, constant_values=True))[1:-1, 1:-1]
    if not occ.any():
        return np.full(occ.shape, np.inf, dtype=np.float32)
    if occ.all():
        return np.full(occ.shape, -np.inf, dtype=np.float32)
    free_u8 = (~occ).view(np.uint8)
    # DIST_MASK_PRECISE is the exact Euclidean transform (Felzenszwalb-Huttenlocher).
    d_free = cv2.distanceTransform(free_u8, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    d_occ = cv2.distanceTransform(occ.view(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    # OpenCV's parallel transform differs run to run in the last bits; distances between
    # cell centres are square roots of integers, so rounding the square restores them
    # exactly and makes the field (and training on it) reproducible.
    d_free = np.sqrt(np.rint(d_free * d_free))
    d_occ = np.sqrt(np.rint(d_occ * d_occ))
    return np.where(occ, 0.5 - d_occ, d_free - 0.5).astype(np.float32)


def cell_potential(s, w1: float = 1.0 / math.pi, w2: float = 0.5):
    """J(s) = w1 * (pi/2 + arctan(w2 - w2 * s)); s = SDF in cells (any shape). J(+inf) = 0."""
    s = np.asarray(s, dtype=np.float64)
    return w1 * (0.5 * math.pi + np.arctan(w2 - w2 * s))


def _check_grid(grid, resolution):
    if not (isinstance(resolution, (int, float)) and math.isfinite(resolution) and resolution > 0):
        raise PotentialError("resolution must be a positive finite number, got %r" % (resolution,))
    g = np.asarray(grid)
    if g.ndim != 2 or g.size == 0:
        raise PotentialError("grid must be a non-empty 2-D array, got shape %s" % (g.shape,))
    return g


def min_sdf_under_footprint(sdf: np.ndarray, resolution: float, polygon, poses) -> np.ndarray:
    """Minimum SDF [cells] over the grid cells the footprint covers at each pose.

    sdf: (H, W) cells; poses: (N, 3) grid frame [m, m, rad]. Returns (N,) float64; the
    footprint is collision-free against the grid exactly when the value is > 0.
    """
    poly = validate_polygon(polygon, "footprint")
    poses = validate_pose(np.atleast_2d(poses), "poses")
    h, w = sdf.shape
    reach = int(math.ceil(float(np.max(np.hypot(poly[:, 0], poly[:, 1]))) / resolution)) + 1
    off = np.arange(-reach, reach + 1)
    dr, dc = [a.ravel() for a in np.meshgrid(off, off, indexing="ij")]  # (M,)
    out = np.empty(len(poses))
    chunk = max(1, 200000 // len(dr))
    for i0 in range(0, len(poses), chunk):
        p = poses[i0:i0 + chunk]  # (n, 3)
        r0 = np.floor(p[:, 1] / resolution).astype(np.int64)
        c0 = np.floor(p[:, 0] / resolution).astype(np.int64)
        rr = r0[:, None] + dr[None, :]  # (n, M)
        cc = c0[:, None] + dc[None, :]
        dx = (cc + 0.5) * resolution - p[:, 0:1]
        dy = (rr + 0.5) * resolution - p[:, 1:2]
        cth, sth = np.cos(p[:, 2:3]), np.sin(p[:, 2:3])
        local = np.stack([cth * dx + sth * dy, -sth * dx + cth * dy], axis=-1)  # (n, M, 2) base frame
        valid = (rr >= 0) & (rr < h) & (cc >= 0) & (cc < w)
        covered = points_in_polygon(local, poly) & valid
        vals = np.where(covered, sdf[np.clip(rr, 0, h - 1), np.clip(cc, 0, w - 1)], np.inf)
        smin = vals.min(axis=1)
        none = ~covered.any(axis=1)
        if none.any():
            inside = (r0 >= 0) & (r0 < h) & (c0 >= 0) & (c0 < w)
            bad = none & ~inside
            if bad.any():
                raise PotentialError(
                    "pose %s covers no grid cell and lies outside the grid" % (p[np.argmax(bad)].tolist(),)
                )
            smin[none] = sdf[r0[none], c0[none]]
        out[i0:i0 + chunk] = smin
    return out


def footprint_potential_batch(sdf: np.ndarray, resolution: float, polygon, poses, w1=1.0 / math.pi, w2=0.5):
    """Footprint potential for many poses on a precomputed SDF.

    sdf: (H, W) cells; poses: (N, 3) grid frame [m, m, rad]. Returns (N,) float64.
    """
    return cell_potential(min_sdf_under_footprint(sdf, resolution, polygon, poses), w1, w2)


def footprint_potential(grid, resolution, polygon, pose, w1=1.0 / math.pi, w2=0.5, unknown_is_occupied=True):
    """Footprint potential of one pose ``(x, y, theta)`` [grid frame] on an occupancy grid.

    grid: (H, W) int values 0..100 / -1 (or bool occupancy). Returns a float in (0, 1) for
    the default weights (0 when the grid has no obstacle).
    """
    g = _check_grid(grid, resolution)
    pose = validate_pose(pose, "pose")
    sdf = sdf_cells(occupancy_mask(g, unknown_is_occupied))
    return float(footprint_potential_batch(sdf, resolution, polygon, pose[None, :], w1, w2)[0])


def footprint_kernels(polygon, resolution: float, angles) -> np.ndarray:
    """Covered-cell kernels for poses on cell centres, one per heading.

    angles: (A,) rad. Returns (A, 2R+1, 2R+1) uint8 with ``k[a, R+dr, R+dc] = 1`` when the
    cell at offset (dr rows, dc cols) from the pose's cell is covered at heading a
    (the layout cv2.erode expects with a centred anchor).
    """
    poly = validate_polygon(polygon, "footprint")
    angles = np.asarray(angles, dtype=np.float64).ravel()
    reach = int(math.ceil(float(np.max(np.hypot(poly[:, 0], poly[:, 1]))) / resolution)) + 1
    off = np.arange(-reach, reach + 1)
    dr, dc = np.meshgrid(off, off, indexing="ij")
    dx, dy = dc * resolution, dr * resolution  # (S, S) offsets of cell centres [m]
    c, s = np.cos(angles)[:, None, None], np.sin(angles)[:, None, None]
    local = np.stack([c * dx + s * dy, -s * dx + c * dy], axis=-1)  # (A, S, S, 2)
    return points_in_polygon(local, poly).astype(np.uint8)


def min_sdf_at_cell_centres(sdf: np.ndarray, kernels: np.ndarray) -> np.ndarray:
    """Minimum SDF under the footprint for every cell-centre pose and kernel heading.

    sdf: (H, W) float32 cells; kernels: (A, S, S) from :func:`footprint_kernels`.
    Returns (A, H, W) float32. Cells whose footprint covers no grid cell fall back to the
    cell's own SDF, as the definition requires.
    """
    sdf32 = np.ascontiguousarray(sdf, dtype=np.float32)
    out = np.empty((len(kernels),) + sdf32.shape, dtype=np.float32)
    for a, k in enumerate(kernels):
        cv2.erode(sdf32, k, dst=out[a])
    if not np.all(kernels[:, kernels.shape[1] // 2, kernels.shape[2] // 2]):
        # Only possible when the footprint does not contain base_link: cells whose covered
        # set lies wholly outside the grid come back as FLT_MAX from the border.
        hole = out >= _FLT_MAX
        out[hole] = np.broadcast_to(sdf32, out.shape)[hole]
    return out


def potential_field(grid, resolution: float, polygon, heading: float, cfg: PotentialConfig = PotentialConfig()):
    """Footprint potential at every cell centre for one heading: (H, W) float64 in [0, 1]."""
    g = _check_grid(grid, resolution)
    if not math.isfinite(heading):
        raise PotentialError("heading must be finite, got %r" % (heading,))
    sdf = sdf_cells(occupancy_mask(g, cfg.unknown_is_occupied, cfg.occupied_threshold))
    mins = min_sdf_at_cell_centres(sdf, footprint_kernels(polygon, resolution, [heading]))[0]
    return cell_potential(mins, cfg.w1, cfg.w2)
