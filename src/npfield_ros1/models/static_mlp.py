"""NPField-StaticMLP: a dynamic scene as a sequence of static frames.

One frame (obstacle drawn where it will be at step k) + one query pose -> one potential.
The horizon takes H frames (encoded as one batch) and H evaluations.
"""

from dataclasses import dataclass, field

import torch

from npfield_ros1.models.common import (
    EncoderConfig, PotentialModel, OccupancyDecoder, mlp, pose_features, sample_local,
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
    batched_jacobian = True  # all-steps Jacobian: 1 forward, H vmapped backwards (17 % faster, measured)

    def __init__(self, cfg: StaticMLPConfig):
        super().__init__(cfg)
        e = cfg.encoder
        self.decoder = OccupancyDecoder(e.map_embed, e.submap_size)
        n_in = e.map_embed + e.fp_embed + e.channels + 4 + 4 * e.fourier
        self.head = mlp([n_in] + [cfg.hidden] * cfg.layers + [1])

    def query(self, enc, poses, obstacle=None):
        """poses (B, Q, 3) [m, m, rad] on each frame's encoding -> (B, Q, 1) potentials."""
        b, q, _ = poses.shape
        local = sample_local(enc["fmap"], poses[..., :2], self.window)  # (B, Q, C)
        ctx = torch.cat([enc["g"], enc["fp"]], -1).unsqueeze(1).expand(b, q, -1)  # (B, Q, E+F)
        x = torch.cat([ctx, local, pose_features(poses, self.window, self.cfg.encoder.fourier)], -1)
        return torch.sigmoid(self.head(x))  # (B, Q, 1)
