"""NPField-DynamicMLP: current frame + obstacle state + query pose -> H potentials from
parallel heads (one small MLP per horizon step on a shared trunk)."""

from dataclasses import dataclass, field

import torch
import torch.nn as nn

from npfield_ros1.models.common import (
    EncoderConfig, PotentialModel, OccupancyDecoder, cat_duals, context_split, flat_modules, gelu_and_grad, mlp,
    obstacle_features, pose_features, pose_features_dual, probe_features_dual, sequential_dual, sigmoid_dual,
)


@dataclass
class DynamicMLPConfig:
    encoder: EncoderConfig = field(default_factory=EncoderConfig)
    hidden: int = 256  # trunk width
    layers: int = 2  # trunk hidden layers
    head_hidden: int = 64  # width of each per-step head
    horizon: int = 10  # H parallel heads


class ParallelHeads(nn.Module):
    """H independent 2-layer MLPs evaluated as one batched einsum."""

    def __init__(self, n_in: int, hidden: int, horizon: int):
        super().__init__()
        self.w1 = nn.Parameter(torch.randn(horizon, n_in, hidden) / n_in ** 0.5)
        self.b1 = nn.Parameter(torch.zeros(horizon, hidden))
        self.w2 = nn.Parameter(torch.randn(horizon, hidden) / hidden ** 0.5)
        self.b2 = nn.Parameter(torch.zeros(horizon))

    def _w1(self):
        """First layers of all heads side by side, (n_in, H * hidden): one GEMM instead of
        einsum's batched one (25 + 18 us for the copy against 75 us at Q = 10, measured)."""
        n_in, hidden = self.w1.shape[1], self.w1.shape[2]
        return self.w1.permute(1, 0, 2).reshape(n_in, -1), hidden

    def forward(self, x):  # (..., n_in) -> (..., H)
        w1, hidden = self._w1()
        h = torch.nn.functional.gelu((x @ w1).unflatten(-1, (-1, hidden)) + self.b1)  # (..., H, hidden)
        return (h * self.w2).sum(-1) + self.b2

    def dual(self, v, t):  # (B, Q, n_in), (B, Q, 3, n_in) -> logits (B, Q, H), (B, Q, 3, H)
        w1, hidden = self._w1()
        h, dh = gelu_and_grad((v @ w1).unflatten(-1, (-1, hidden)) + self.b1)  # (B, Q, H, hidden)
        th = (t @ w1).unflatten(-1, (-1, hidden)) * dh.unsqueeze(2)  # (B, Q, 3, H, hidden)
        return (h * self.w2).sum(-1) + self.b2, (th * self.w2).sum(-1)


class DynamicMLP(PotentialModel):
    variant = "dynamic_mlp"
    dynamic = True  # consumes the k = 0 frame and the obstacle state

    def __init__(self, cfg: DynamicMLPConfig):
        super().__init__(cfg)
        e = cfg.encoder
        self.decoder = OccupancyDecoder(e.map_embed, e.submap_size)
        # + obstacle (4) + robot-minus-obstacle offset in the obstacle's frame and its length (3)
        n_in = e.map_embed + e.fp_embed + e.probe_width() + 4 + 4 * e.fourier + 4 + 3
        self.trunk = nn.Sequential(mlp([n_in] + [cfg.hidden] * cfg.layers), nn.GELU())
        self.heads = ParallelHeads(cfg.hidden, cfg.head_hidden, cfg.horizon)
        # The trunk's leaf modules, flattened once (every query splits off the first); a
        # tuple, so they are not registered twice (the state_dict keeps its keys).
        mods = flat_modules(self.trunk)
        self._trunk_split = (mods[0], mods[1:])

    def _first_layer(self, enc, obstacle):
        """The trunk's first layer split at the context (:func:`context_split`): the term of
        the embeddings and the obstacle state (B, 1, hidden), the weight of the pose-dependent
        inputs (F, hidden), and the trunk's remaining modules."""
        ctx = torch.cat([enc["g"], enc["fp"], obstacle_features(obstacle, self.window)], -1)  # (B, E+F+4)
        first, rest = self._trunk_split
        return context_split(first, ctx) + (rest,)

    def _pose_inputs(self, enc, poses, obstacle):
        """(B, Q, F) inputs that depend on the pose: probes, pose features, relative position."""
        return torch.cat([self.probe(enc, poses), pose_features(poses, self.window, self.cfg.encoder.fourier),
                          relative_features(poses, obstacle)], -1)

    def query(self, enc, poses, obstacle):
        """poses (B, Q, 3), obstacle (B, 3) state at k = 0 -> (B, Q, H) potentials."""
        term, w, rest = self._first_layer(enc, obstacle)
        h = term + self._pose_inputs(enc, poses, obstacle) @ w  # (B, Q, hidden)
        for m in rest:
            h = m(h)
        return torch.sigmoid(self.heads(h))  # (B, Q, H)

    def query_jacobian(self, enc, poses, obstacle):
        """:meth:`query` and its exact Jacobian by forward mode: (B, Q, H), (B, Q, H, 3)."""
        term, w, rest = self._first_layer(enc, obstacle)
        v, t = cat_duals([
            probe_features_dual(enc, poses, self.probe_mat, self.window),
            pose_features_dual(poses, self.window, self.cfg.encoder.fourier),
            relative_features_dual(poses, obstacle),
        ])  # (B, Q, F), (B, Q, 3, F)
        return sigmoid_dual(*self.heads.dual(*sequential_dual(rest, term + v @ w, t @ w)))


def relative_features(poses, obstacle):
    """Robot position relative to the obstacle, in the obstacle's heading frame [m]: (B, Q, 3)."""
    d = poses[..., :2] - obstacle[:, None, :2]
    c, s = torch.cos(obstacle[:, None, 2:3]), torch.sin(obstacle[:, None, 2:3])
    along = c * d[..., 0:1] + s * d[..., 1:2]
    across = -s * d[..., 0:1] + c * d[..., 1:2]
    return torch.cat([along, across, torch.sqrt((d ** 2).sum(-1, keepdim=True) + 1e-6)], -1)


def relative_features_dual(poses, obstacle):
    """:func:`relative_features` as a dual: (B, Q, 3), (B, Q, 3, 3)."""
    v = relative_features(poses, obstacle)
    d = poses[..., :2] - obstacle[:, None, :2]  # (B, Q, 2)
    c, s = torch.cos(obstacle[:, None, 2:3]), torch.sin(obstacle[:, None, 2:3])  # (B, 1, 1)
    c, s = c.expand_as(d[..., :1]), s.expand_as(d[..., :1])
    r = v[..., 2:3]
    zero = torch.zeros_like(r)
    gx = torch.cat([c, -s, d[..., 0:1] / r], -1)  # d/dx of (along, across, distance)
    gy = torch.cat([s, c, d[..., 1:2] / r], -1)
    return v, torch.stack([gx, gy, torch.cat([zero, zero, zero], -1)], 2)
