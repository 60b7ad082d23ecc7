"""NPField-StaticMLP: a dynamic scene as a sequence of static frames.

One frame (obstacle drawn where it will be at step k) + one query pose -> one potential.
The horizon takes H frames (encoded as one batch) and H evaluations.
"""

from dataclasses import dataclass, field

import torch

from npfield_ros1.models.common import (
    EncoderConfig, PotentialModel, OccupancyDecoder, cat_duals, constant_dual, mlp, pose_features, pose_features_dual,
    probe_features_dual, sequential_dual, sigmoid_dual,
)


@dataclass
class StaticMLPConfig:
    encoder: EncoderConfig = field(default_factory=EncoderConfig)
    hidden: int = 256  # MLP width: ~0.2 M parameters in the head, fast on a CPU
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
        """:meth:`query` and its exact Jacobian by forward mode: (B, Q, 1), (B, Q, 1, 3)."""
        v, t = cat_duals([
            constant_dual(self._context(enc, poses.shape[1])),
            probe_features_dual(enc, poses, self.probes, self.window),
            pose_features_dual(poses, self.window, self.cfg.encoder.fourier),
        ])
        return sigmoid_dual(*sequential_dual(self.head, v, t))
