"""Training batches from a :class:`PotentialDataset`.

A batch is ``B`` frames (sub-map, direction, footprint) with ``Q`` random queries (cell,
stored heading) each. Shapes: grid (B, S, S) int8, fp (B, S, S) uint8, poses (B, Q, 3),
obstacle (B, 4) at k = 0 (x, y, heading, speed), target (B, Q, H') and dist (B, Q, H') where H' = H for the
dynamic variants (steps 1..H of one direction) and 1 for StaticMLP (one frame).
"""

import numpy as np
import torch

from npfield_ros1.dataset import PotentialDataset
from npfield_ros1.dataset.labels import dequantise
from npfield_ros1.geometry import Footprint, validate_polygon
from npfield_ros1.models.features import NO_OBSTACLE
from npfield_ros1.models.errors import ModelError


class BatchSampler:
    def __init__(self, ds: PotentialDataset, split: str, dynamic: bool, seed: int, stress: bool = False,
                 near_dynamic: float = 0.0, near_radius: float = 1.25):
        if not 0.0 <= near_dynamic <= 1.0 or not near_radius > 0:
            raise ModelError("near_dynamic must lie in [0, 1] and near_radius (m) be positive")
        self.ds, self.dynamic, self.stress = ds, dynamic, stress
        self.near_dynamic, self.near_radius = near_dynamic, near_radius
        self.ids = np.asarray(ds.split("stress" if stress else split))
        if len(self.ids) == 0:
            raise ModelError("%s: split %r is empty" % (ds.root, split))
        self.rng = np.random.default_rng(seed)
        obs = ds.config["obstacle"]
        self.h, self.nd = obs["horizon"], obs["headings"]
        self.size, self.res = ds.size, ds.resolution
        self.fp_images = np.stack([
            Footprint(n, validate_polygon(p)).image(self.size, self.res) for n, p in ds.footprints.items()
        ])  # (F, S, S)
        self.xy = ds.cell_centres()  # (C, 2)

    def frame(self, i, d, f, cells, ps, step=None):
        """One frame's tensors as numpy.

        ``step``: None = dynamic sample (frame k=0, targets k=1..H), "absent" = dynamic
        sample of the static frame with no obstacle, 0 = static frame, k = frame k.
        """
        ds = self.ds
        theta = ds.get("theta", i)[cells, ps]  # (Q,)
        poses = np.column_stack([self.xy[cells], theta]).astype(np.float32)  # (Q, 3)
        if self.stress:
            labels, frames, obstacles = ds.stress("labels", i, raw=True), ds.stress("frames", i), ds.stress("obstacles", i)
            v0 = 0
        else:
            labels, frames, obstacles = ds.get("labels", i), ds.get("frames", i), ds.get("obstacles", i)
            v0 = 1
        obs_track = np.array(obstacles[d], dtype=np.float32)  # (H+1, 4), a writable copy for torch
        if step == "absent":  # a dynamic model's sample without a moving obstacle
            target = np.repeat(np.asarray(labels[0, f, cells, ps])[:, None], self.h, axis=1)
            dist = np.full(target.shape, np.inf, dtype=np.float32)
            return (np.array(ds.get("submaps", i)), self.fp_images[f], poses, np.asarray(NO_OBSTACLE, np.float32),
                    dequantise(target), dist)
        if step is None:
            vs = v0 + d * self.h + np.arange(self.h)
            target = np.asarray(labels[vs[:, None], f, cells[None, :], ps[None, :]]).T  # (Q, H)
            grid = np.array(frames[d, 0])
            centres = obs_track[1:, :2]  # (H, 2)
        elif step == 0:
            target = np.asarray(labels[0, f, cells, ps])[:, None]
            grid = np.array(ds.get("submaps", i))
            centres = np.full((1, 2), np.inf, dtype=np.float32)
        else:
            target = np.asarray(labels[v0 + d * self.h + step - 1, f, cells, ps])[:, None]
            grid = np.array(frames[d, step])
            centres = obs_track[step:step + 1, :2]
        dist = np.sqrt(((poses[:, None, :2] - centres[None]) ** 2).sum(-1))  # (Q, H')
        target = dequantise(target)
        return grid, self.fp_images[f], poses, obs_track[0], target, dist.astype(np.float32)

    def _near_track(self, i, d, cells):
        """Redraw a ``near_dynamic`` share of ``cells`` among cells within ``near_radius`` of
        the obstacle's positions k = 1..H: only there does the potential change over the
        horizon, and uniform cells put about one sample (query, step) in nine within 1 m."""
        track = np.asarray(self.ds.get("obstacles", i)[d])[1:, :2]  # (H, 2) m, window frame
        d2 = ((self.xy[:, None, :] - track[None]) ** 2).sum(-1).min(1)  # (C,) m^2
        near = np.flatnonzero(d2 < self.near_radius ** 2)
        n = int(round(self.near_dynamic * len(cells)))
        if near.size and n:
            cells = cells.copy()
            cells[:n] = self.rng.choice(near, n)
        return cells

    def sample(self, frames: int, queries: int):
        cols = {k: [] for k in ("grid", "fp", "poses", "obstacle", "target", "dist")}
        n_cells = self.size * self.size
        p_per = self.ds.get("theta", int(self.ids[0])).shape[1]
        for _ in range(frames):
            i = int(self.rng.choice(self.ids))
            d = int(self.rng.integers(self.nd))
            f = int(self.rng.integers(len(self.fp_images)))
            cells = self.rng.integers(0, n_cells, queries)
            ps = self.rng.integers(0, p_per, queries)
            if self.dynamic:
                step = "absent" if (not self.stress and self.rng.random() < 1 / 31) else None
                if step is None and self.near_dynamic > 0:
                    cells = self._near_track(i, d, cells)
            else:
                step = int(self.rng.integers(1, self.h + 1)) if (self.stress or self.rng.random() > 1 / 31) else 0
            for k, v in zip(cols, self.frame(i, d, f, cells, ps, step)):
                cols[k].append(v)
        return {k: torch.from_numpy(np.stack(v)) for k, v in cols.items()}
