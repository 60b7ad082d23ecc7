"""Phase 2 of generation: render obstacle frames and compute the exact labels of one sub-map.

Per frame: SDF (exact EDT), then for each heading bin one erosion of the SDF with that
heading's footprint kernel (see :mod:`npfield_ros1.potential.reference`), then each
cell's stored headings are gathered and mapped through J.
"""

import math

import numpy as np

from npfield_ros1.dataset.config import DatasetConfig
from npfield_ros1.dataset.sampling import SubmapPlan, heading_bins, obstacle_poses, plan_speed
from npfield_ros1.geometry import obstacle_cells
from npfield_ros1.potential import cell_potential, footprint_kernels, min_sdf_at_cell_centres, occupancy_mask, sdf_cells

LABEL_SCALE = 65535  # labels are stored as uint16 round(J * 65535): max error 7.6e-6


def quantise(j: np.ndarray) -> np.ndarray:
    return np.rint(np.clip(j, 0.0, 1.0) * LABEL_SCALE).astype(np.uint16)


def dequantise(q: np.ndarray) -> np.ndarray:
    return np.asarray(q, dtype=np.float32) * np.float32(1.0 / LABEL_SCALE)


def plan_kernels(plan: SubmapPlan, polygons, cfg: DatasetConfig):
    """Per footprint, the (bins, K, K) kernels of this sub-map's rotated heading bins."""
    angles = heading_bins(plan.angle_offset, cfg.orientations.bins).astype(np.float64)
    return [footprint_kernels(p, cfg.resolution, angles) for p in polygons]


def render_frames(plan: SubmapPlan, cfg: DatasetConfig, reverse: bool = False):
    """Frames with the obstacle drawn at k = 0..H for every direction.

    Returns frames (D, H+1, S, S) int8 and obstacle states (D, H+1, 4) float32 [sub-map
    frame]: x, y, heading and the direction's speed [m/s].
    ``reverse`` flips every heading by pi (the direction-reversal stress set).
    """
    nd, hz = cfg.obstacle.headings, cfg.obstacle.horizon
    frames = np.empty((nd, hz + 1) + plan.grid.shape, dtype=np.int8)
    poses = np.empty((nd, hz + 1, 4), dtype=np.float32)
    for d in range(nd):
        off = 2 * math.pi * d / nd + (math.pi if reverse else 0.0)
        speed = plan_speed(plan, d, cfg)
        track = obstacle_poses(plan.obstacle_start, off, cfg, speed)
        poses[d, :, :3] = track
        poses[d, :, 3] = speed
        for k in range(hz + 1):
            f = plan.grid.copy()
            rr, cc = obstacle_cells(track[k], cfg.obstacle, cfg.resolution, f.shape)
            f[rr, cc] = 100
            frames[d, k] = f
    return frames, poses


def frame_labels(grid: np.ndarray, kernels, bin_idx: np.ndarray, cfg: DatasetConfig) -> np.ndarray:
    """(F, S*S, P) uint16 labels of one frame for every footprint."""
    pc = cfg.potential
    sdf = sdf_cells(occupancy_mask(grid, pc.unknown_is_occupied, pc.occupied_threshold))
    cells = np.arange(sdf.size)[:, None]
    out = np.empty((len(kernels), sdf.size, bin_idx.shape[1]), dtype=np.uint16)
    for f, kf in enumerate(kernels):
        mins = min_sdf_at_cell_centres(sdf, kf).reshape(len(kf), -1)  # (bins, S*S)
        out[f] = quantise(cell_potential(mins[bin_idx, cells], pc.w1, pc.w2))
    return out


def label_plan(plan: SubmapPlan, kernels, cfg: DatasetConfig, reverse: bool = False):
    """Labels of the static frame (unless ``reverse``) and every dynamic frame k = 1..H.

    Returns frames (D, H+1, S, S), states (D, H+1, 4), labels (V, F, S*S, P) with
    V = 1 + D*H (static first, then direction-major, step-minor) or D*H when ``reverse``.
    """
    frames, poses = render_frames(plan, cfg, reverse)
    nd, hz = cfg.obstacle.headings, cfg.obstacle.horizon
    v0 = 0 if reverse else 1
    labels = np.empty((v0 + nd * hz, len(kernels), plan.bin_idx.shape[0], plan.bin_idx.shape[1]), dtype=np.uint16)
    if not reverse:
        labels[0] = frame_labels(plan.grid, kernels, plan.bin_idx, cfg)
    for d in range(nd):
        for k in range(1, hz + 1):
            labels[v0 + d * hz + k - 1] = frame_labels(frames[d, k], kernels, plan.bin_idx, cfg)
    return frames, poses, labels
