"""NPField-StaticMLP: a dynamic scene as a sequence of static frames.

One frame (obstacle drawn where it will be at step k) + one query pose -> one potential.
The horizon takes H frames (encoded as one batch) and H evaluations.
"""

from dataclasses import dataclass, field

import torch

from npfield_ros1.models.common import (
    EncoderConfig, PotentialModel, OccupancyDecoder, mlp, pose_features,
)


@dataclass
class StaticMLPConfig:
    encoder: EncoderConfig = field(default_factory=EncoderConfig)
    hidden: int = 128  # MLP width: 256 measured 2.3 ms for potential + Jacobian (N = 10 x H), 128 meets the 2 ms target
    layers: int = 3  # hidden layers of the head
    horizon: int = 10  # steps the inference API returns (one frame each)


class StaticMLP(PotentialModel):
    variant = "static_mlp"
    dynamic = False  # consumes frames with the obstacle drawn, not the obstacle state

    def __init__(self, cfg: StaticMLPConfig):
        super().__init__(cfg)
        e = cfg.encoder
        self.decoder = OccupancyDecoder(e.map_embed, e.submap_size)
        n_in = e.map_embed + e.fp_embed + e.probe_width() + 4 + 4 * e.fourier
        self.head = mlp([n_in] + [cfg.hidden] * cfg.layers + [1])

    def _context(self, enc, q):
        ctx = torch.cat([enc["g"], enc["fp"]], -1)
        return ctx.unsqueeze(1).expand(ctx.shape[0], q, -1)  # (B, Q, E+F)

    def query(self, enc, poses, obstacle=None):
        """poses (B, Q, 3) [m, m, rad] on each frame's encoding -> (B, Q, 1) potentials."""
        x = torch.cat([self._context(enc, poses.shape[1]), self.probe(enc, poses),
                       pose_features(poses, self.window, self.cfg.encoder.fourier)], -1)
        return torch.sigmoid(self.head(x))  # (B, Q, 1)

    def query_jacobian(self, enc, poses, obstacle=None):
        """:meth:`query` and its exact Jacobian: (B, Q, 1), (B, Q, 1, 3).

        One output per query, so a single reverse pass gives every row of the Jacobian
        (each output depends on its own pose only): 1.8x faster than the forward mode the
        other variants use (three tangents), measured.
        """
        with torch.enable_grad():
            p = poses.detach().clone().requires_grad_(True)
            y = self.query(enc, p)  # (B, Q, 1)
            (g,) = torch.autograd.grad(y.sum(), p)  # (B, Q, 3)
        return y.detach(), g.unsqueeze(2)
