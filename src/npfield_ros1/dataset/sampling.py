"""Phase 1 of generation: source maps, sub-map windows, obstacle starts, query headings.

All random choices are drawn here, sequentially from one seeded generator, so the
dataset is a deterministic function of the seed regardless of how many workers label it.
"""

import hashlib
import logging
import math
from dataclasses import dataclass
from typing import List, Tuple

import cv2
import numpy as np

from npfield_ros1.dataset.config import DatasetConfig
from npfield_ros1.dataset.errors import DatasetError
from npfield_ros1.geometry import points_in_polygon, rectangle_polygon
from npfield_ros1.maps import GridMap, MapError, city_map, load_map, office_map
from npfield_ros1.potential import footprint_kernels, occupancy_mask

log = logging.getLogger(__name__)

MAX_TRIES_PER_SUBMAP = 200  # windows tried per accepted sub-map before giving up on the sources


@dataclass
class SubmapPlan:
    """Everything random about one sub-map."""

    source: int  # index into the loaded sources
    row: int  # window's lower-left cell in the source map
    col: int
    grid: np.ndarray  # (S, S) int8 occupancy values
    obstacle_start: Tuple[float, float, float]  # (x, y, heading) of direction 0 at k = 0 [sub-map frame]
    angle_offset: float  # rotation of the heading bins [rad], in [0, 2 pi / bins)
    bin_idx: np.ndarray  # (S*S, per_cell) uint8 heading bin of each query


def load_sources(cfg: DatasetConfig, rng: np.random.Generator) -> Tuple[List[GridMap], List[float], List[str]]:
    """Build/load every source map at ``cfg.resolution``; returns maps, weights, skipped notes."""
    maps, weights, skipped = [], [], []
    for i, src in enumerate(cfg.sources):
        if src.kind in ("city", "office"):
            gen = city_map if src.kind == "city" else office_map
            for _ in range(src.count):
                maps.append(gen(rng, src.size_m, cfg.resolution))
                weights.append(src.weight / src.count)
            continue
        path = cfg.resolve(src.path)
        if not path.exists():
            if src.optional:
                skipped.append("%s (missing, optional)" % path)
                log.warning("map source %s is missing; skipped (optional)", path)
                continue
            raise DatasetError("sources[%d].path: %s not found" % (i, path))
        try:
            m = load_map(path, cfg.resolution, src.resolution)
        except MapError as exc:
            raise DatasetError("sources[%d]: %s" % (i, exc)) from None
        if min(m.shape) < cfg.submap_size:
            raise DatasetError("sources[%d]: %s is smaller than one sub-map" % (i, path))
        maps.append(m)
        weights.append(src.weight)
    if not maps:
        raise DatasetError("no usable map source (skipped: %s)" % ", ".join(skipped))
    return maps, weights, skipped


def obstacle_poses(start, heading_offset: float, cfg: DatasetConfig) -> np.ndarray:
    """(H+1, 3) obstacle poses at k = 0..H for the direction ``start[2] + heading_offset``."""
    ob = cfg.obstacle
    th = start[2] + heading_offset
    k = np.arange(ob.horizon + 1, dtype=np.float64)
    step = ob.speed * ob.dt * k
    return np.stack([start[0] + step * math.cos(th), start[1] + step * math.sin(th), np.full_like(k, th)], axis=1)


def obstacle_cells(pose, cfg: DatasetConfig, shape) -> Tuple[np.ndarray, np.ndarray]:
    """Row and column indices of the grid cells whose centre is in the obstacle at ``pose``."""
    _, rr, cc = obstacle_cells_batch([pose], cfg, shape)
    return rr, cc


def obstacle_cells_batch(poses, cfg: DatasetConfig, shape) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`obstacle_cells` for K poses at once (an obstacle over the horizon): indices
    (pose k, row, col) of every covered cell, row-major within each pose.

    One point-in-polygon call over the cells of the union of the poses' bounding boxes,
    each pose's result limited to its own box, so the cells are exactly the per-pose ones
    (the inference API renders H frames per re-plan: 0.1 ms instead of 0.5).
    """
    p = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    ob, res = cfg.obstacle, cfg.resolution
    rect = rectangle_polygon(ob.length, ob.width)
    reach = 0.5 * math.hypot(ob.length, ob.width)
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


def _room_kernels(cfg: DatasetConfig, polygon) -> np.ndarray:
    return footprint_kernels(polygon, cfg.resolution, np.linspace(0, math.pi, 4, endpoint=False))


def _has_room(occ: np.ndarray, kernels: np.ndarray) -> bool:
    """True when the robot fits somewhere in the window at one of the test headings."""
    occ_u8 = occ.astype(np.uint8)
    for k in kernels:
        hit = cv2.dilate(occ_u8, k, borderType=cv2.BORDER_CONSTANT, borderValue=0)
        if not hit.all():
            return True
    return False


def sample_plans(cfg: DatasetConfig, polygons, rng: np.random.Generator, maps, weights, progress=None) -> List[SubmapPlan]:
    """Draw ``cfg.num_submaps`` unique, usable sub-maps with their obstacle and headings."""
    s = cfg.submap_size
    p = np.asarray(weights, dtype=np.float64)
    p /= p.sum()
    room = _room_kernels(cfg, polygons[0])
    seen, plans = set(), []
    tries = 0
    bins, per_cell = cfg.orientations.bins, cfg.orientations.per_cell
    while len(plans) < cfg.num_submaps:
        tries += 1
        if tries > MAX_TRIES_PER_SUBMAP * (len(plans) + 1):
            raise DatasetError(
                "could only find %d usable unique sub-maps of %d in the sources" % (len(plans), cfg.num_submaps)
            )
        si = int(rng.choice(len(maps), p=p))
        m = maps[si]
        h, w = m.shape
        r, c = int(rng.integers(0, h - s + 1)), int(rng.integers(0, w - s + 1))
        grid = m.data[r:r + s, c:c + s]
        occ = occupancy_mask(grid, cfg.potential.unknown_is_occupied)
        frac = occ.mean()
        if frac < 0.01 or frac > 0.7:
            continue  # empty windows teach nothing; full ones have no room to drive
        key = hashlib.sha1(np.ascontiguousarray(grid).tobytes()).digest()
        if key in seen:
            continue
        if not _has_room(occ, room):
            continue
        start = _obstacle_start(cfg, occ, rng)
        if start is None:
            continue
        seen.add(key)
        offset = float(rng.uniform(0.0, 2 * math.pi / bins))
        bin_idx = np.argsort(rng.random((s * s, bins)), axis=1)[:, :per_cell].astype(np.uint8)
        plans.append(SubmapPlan(si, r, c, np.ascontiguousarray(grid, dtype=np.int8), start, offset, bin_idx))
        if progress is not None:
            progress.update(1)
    return plans


def _obstacle_start(cfg: DatasetConfig, occ: np.ndarray, rng: np.random.Generator):
    """A start pose whose rectangle lies in free space for every heading, or None."""
    free_r, free_c = np.nonzero(~occ)
    if len(free_r) == 0:
        return None
    nh = cfg.obstacle.headings
    side = cfg.submap_size * cfg.resolution
    fallback = None
    for _ in range(50):
        i = int(rng.integers(0, len(free_r)))
        x, y = (free_c[i] + 0.5) * cfg.resolution, (free_r[i] + 0.5) * cfg.resolution
        th0 = float(rng.uniform(-math.pi, math.pi))
        ok = True
        for j in range(nh):
            rr, cc = obstacle_cells((x, y, th0 + 2 * math.pi * j / nh), cfg, occ.shape)
            if occ[rr, cc].any():
                ok = False
                break
        if not ok:
            continue
        # Prefer starts whose every track ends inside the window, so that the horizon
        # frames keep the obstacle in view; accept a leaving track only as a fallback.
        ends = [obstacle_poses((x, y, th0), 2 * math.pi * j / nh, cfg)[-1] for j in range(nh)]
        if all(0.0 <= e[0] <= side and 0.0 <= e[1] <= side for e in ends):
            return (float(x), float(y), th0)
        if fallback is None:
            fallback = (float(x), float(y), th0)
    return fallback


def heading_bins(offset: float, bins: int) -> np.ndarray:
    """(bins,) float32 headings [rad]; float32 so the stored pose is the labelled pose exactly."""
    return (offset + 2 * math.pi * np.arange(bins) / bins - math.pi).astype(np.float32)
