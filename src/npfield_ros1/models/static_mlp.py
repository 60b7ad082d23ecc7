"""NPField-StaticMLP: a dynamic scene as a sequence of static frames.

One frame (obstacle drawn where it will be at step k) + one query pose -> one potential.
The horizon takes H frames (encoded as one batch) and H evaluations.
"""

from dataclasses import dataclass, field

import torch
import torch.nn.functional as F

from npfield_ros1.models.base import PotentialModel, context_split, mlp
from npfield_ros1.models.encoders import EncoderConfig, OccupancyDecoder
from npfield_ros1.models.features import pose_features
from npfield_ros1.models.jacobians import gelu_and_grad, pose_features_vjp, probe_features_vjp


@dataclass
class StaticMLPConfig:
    encoder: EncoderConfig = field(default_factory=EncoderConfig)
    hidden: int = 128  # MLP width: 256 missed the 2 ms target of potential + Jacobian (N = 10 x H)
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

    def _logits(self, enc, poses, with_grad: bool = False):
        """Head pass on (B, Q, 3) poses: pre-activations of every layer (the last is the
        logit, (B, Q, 1)), the GELUs' derivatives (``with_grad``, else empty), the
        pose-dependent inputs' split (probe width) and the first layer's weight on them
        (F, hidden).

        The first layer meets the frame's embeddings once per frame (:func:`context_split`).
        """
        first, *rest = self.head[::2]  # the Linear layers; a GELU sits between each pair
        term, w = context_split(first, torch.cat([enc["g"], enc["fp"]], -1))  # (B, 1, hidden), (F, hidden)
        probe = self.probe(enc, poses)  # (B, Q, K*C')
        x = torch.cat([probe, pose_features(poses, self.window, self.cfg.encoder.fourier)], -1)  # (B, Q, F)
        zs, d_act = [term + x @ w], []  # (B, Q, hidden)
        for lin in rest:
            if with_grad:
                h, d = gelu_and_grad(zs[-1])
                d_act.append(d)
            else:
                h = F.gelu(zs[-1])
            zs.append(F.linear(h, lin.weight, lin.bias))
        return zs, d_act, probe.shape[-1], w

    def query(self, enc, poses, obstacle=None):
        """poses (B, Q, 3) [m, m, rad] on each frame's encoding -> (B, Q, 1) potentials."""
        return torch.sigmoid(self._logits(enc, poses)[0][-1])  # (B, Q, 1)

    def query_jacobian(self, enc, poses, obstacle=None):
        """:meth:`query` and its exact Jacobian: (B, Q, 1), (B, Q, 1, 3).

        One output per query, so a single reverse pass gives every row of the Jacobian
        (each output depends on its own pose only), written out by hand instead of
        autograd's graph, which at inference sizes costs more than the arithmetic.
        """
        zs, d_act, n_probe, w = self._logits(enc, poses, with_grad=True)
        y = torch.sigmoid(zs[-1])  # (B, Q, 1)
        lins = self.head[::2]
        g = y * (1.0 - y)  # d y / d logit
        for lin, d in zip(reversed(lins[1:]), reversed(d_act)):
            g = (g @ lin.weight) * d  # w.r.t. the pre-activation below
        g = g @ w.T  # w.r.t. the pose-dependent inputs x (B, Q, F)
        jac = (probe_features_vjp(enc, poses, self.probe_mat, self.window, g[..., :n_probe])
               + pose_features_vjp(poses, self.window, self.cfg.encoder.fourier, g[..., n_probe:]))
        return y, jac.unsqueeze(2)
