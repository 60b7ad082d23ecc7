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
from npfield_ros1.geometry import obstacle_cells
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
    speeds: Tuple[float, ...] = ()  # m/s of each direction; () = obstacle.speed for all (older recipes)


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


def obstacle_poses(start, heading_offset: float, cfg: DatasetConfig, speed: float = None) -> np.ndarray:
    """(H+1, 3) obstacle poses at k = 0..H for the direction ``start[2] + heading_offset``
    at ``speed`` [m/s] (``cfg.obstacle.speed`` when None)."""
    ob = cfg.obstacle
    th = start[2] + heading_offset
    k = np.arange(ob.horizon + 1, dtype=np.float64)
    step = (ob.speed if speed is None else speed) * ob.dt * k
    return np.stack([start[0] + step * math.cos(th), start[1] + step * math.sin(th), np.full_like(k, th)], axis=1)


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
        speeds = _draw_speeds(cfg, rng)
        start = _obstacle_start(cfg, occ, rng, speeds)
        if start is None:
            continue
        seen.add(key)
        offset = float(rng.uniform(0.0, 2 * math.pi / bins))
        bin_idx = np.argsort(rng.random((s * s, bins)), axis=1)[:, :per_cell].astype(np.uint8)
        plans.append(SubmapPlan(si, r, c, np.ascontiguousarray(grid, dtype=np.int8), start, offset, bin_idx, speeds))
        if progress is not None:
            progress.update(1)
    return plans


def _draw_speeds(cfg: DatasetConfig, rng: np.random.Generator) -> Tuple[float, ...]:
    """One speed per direction from ``cfg.obstacle_speeds``; () (every direction at
    obstacle.speed, no draw) without that section, so older recipes keep their datasets."""
    if cfg.obstacle_speeds is None:
        return ()
    return tuple(float(v) for v in cfg.obstacle_speeds.sample(rng, cfg.obstacle.headings))


def plan_speed(plan: SubmapPlan, d: int, cfg: DatasetConfig) -> float:
    """Speed [m/s] of direction ``d`` of ``plan``."""
    return plan.speeds[d] if plan.speeds else cfg.obstacle.speed


def _obstacle_start(cfg: DatasetConfig, occ: np.ndarray, rng: np.random.Generator, speeds=()):
    """A start pose whose rectangle lies in free space for every heading, or None."""
    free_r, free_c = np.nonzero(~occ)
    if len(free_r) == 0:
        return None
    nh = cfg.obstacle.headings
    side = cfg.submap_size * cfg.resolution
    track_speeds = list(speeds) if speeds else [cfg.obstacle.speed] * nh
    fallback = None
    for _ in range(50):
        i = int(rng.integers(0, len(free_r)))
        x, y = (free_c[i] + 0.5) * cfg.resolution, (free_r[i] + 0.5) * cfg.resolution
        th0 = float(rng.uniform(-math.pi, math.pi))
        ok = True
        for j in range(nh):
            rr, cc = obstacle_cells((x, y, th0 + 2 * math.pi * j / nh), cfg.obstacle, cfg.resolution, occ.shape)
            if occ[rr, cc].any():
                ok = False
                break
        if not ok:
            continue
        # Prefer starts whose every short track ends inside the window, so that the horizon
        # frames keep the obstacle in view; accept a leaving track only as a fallback.
        # Tracks longer than half the window (a fast walker) cannot all stay in view from one
        # start, so they are not asked to: searching for it tripled the sampling time.
        ends = [obstacle_poses((x, y, th0), 2 * math.pi * j / nh, cfg, v)[-1] for j, v in enumerate(track_speeds)
                if v * cfg.obstacle.dt * cfg.obstacle.horizon <= side / 2]
        if all(0.0 <= e[0] <= side and 0.0 <= e[1] <= side for e in ends):
            return (float(x), float(y), th0)
        if fallback is None:
            fallback = (float(x), float(y), th0)
    return fallback


def heading_bins(offset: float, bins: int) -> np.ndarray:
    """(bins,) float32 headings [rad]; float32 so the stored pose is the labelled pose exactly."""
    return (offset + 2 * math.pi * np.arange(bins) / bins - math.pi).astype(np.float32)
