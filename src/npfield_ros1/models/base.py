"""What the three variants share: the encoders' pass, the training forward, and the
layer helpers (MLP stacks, the first layer split at the pose-independent context)."""

import torch
import torch.nn as nn
import torch.nn.functional as F

from npfield_ros1.models.encoders import FootprintEncoder, MapEncoder
from npfield_ros1.models.features import probe_features, probe_matrix


def context_split(lin: nn.Linear, ctx: torch.Tensor):
    """A first layer on ``cat([ctx, x], -1)`` taken apart: ctx's term once per batch entry,
    (B, 1, out) with the bias, and the weight that x meets, (F, out) (a view, no copy).

    ``term + x @ w`` is the same layer without copying the pose-independent context (map,
    footprint [, obstacle] embeddings) to every query, and forward-mode tangents then skip
    its zero rows.
    """
    n = ctx.shape[-1]
    return F.linear(ctx, lin.weight[:, :n], lin.bias).unsqueeze(1), lin.weight.T[n:]


def flat_modules(seq: nn.Module):
    """The leaf modules of nested Sequentials, in order."""
    out = []
    for m in seq.children():
        out.extend(flat_modules(m) if isinstance(m, nn.Sequential) else [m])
    return out


def mlp(sizes, act=nn.GELU):
    layers = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2:
            layers.append(act())
    return nn.Sequential(*layers)


class PotentialModel(nn.Module):
    """What the three variants share: the encoders' pass and the training forward.

    Subclasses set ``decoder`` and implement ``query``.
    """

    def __init__(self, cfg):
        super().__init__()
        self.cfg = cfg
        e = cfg.encoder
        self.window = e.submap_size * e.resolution  # m, side of the sub-map
        self.map_enc = MapEncoder(e)
        self.fp_enc = FootprintEncoder(e)
        px, py = torch.meshgrid(torch.tensor(e.probe_x), torch.tensor(e.probe_y), indexing="ij")
        self.register_buffer("probes", torch.stack([px.ravel(), py.ravel()], -1).float(), persistent=False)  # (K, 2)
        self.register_buffer("probe_mat", probe_matrix(self.probes), persistent=False)  # (4, 2K)

    def forward(self, grid, fp_img, poses, obstacle=None):
        """Training pass (what DistributedDataParallel wraps): potentials and occupancy logits."""
        enc = self.encode(grid, fp_img)
        pred = self.query(enc, poses, obstacle)
        return pred, self.aux_logits(enc)

    def encode(self, grid, fp_img=None, fp_embedding=None):
        """grid (B, S, S) int8, fp_img (B, S, S) -> per-frame encoding: feature map, embeddings.

        ``fp_embedding`` (1, F) replaces ``fp_img`` when the caller already has the
        footprint's embedding (the inference API keeps one per robot footprint).
        """
        fmap, g, sdf = self.map_enc(grid)
        fp = self.fp_enc(fp_img) if fp_embedding is None else fp_embedding.expand(g.shape[0], -1)
        enc = {"fmap": fmap, "g": g, "fp": fp}
        if sdf is not None:
            enc["sdf"] = sdf
        return enc

    def query_stage(self, enc, poses, obstacle=None):
        """poses (B, H, 3), pose k at step k -> (B, H): what an MPC stage reads. Here the
        diagonal of ``query``; a model whose steps can be evaluated apart overrides it."""
        return torch.diagonal(self.query(enc, poses, obstacle), dim1=1, dim2=2)

    def probe(self, enc, poses):
        """(B, Q, 3) poses -> (B, Q, K * (C [+ 1])) features under the footprint."""
        return probe_features(enc, poses, self.probe_mat, self.window)

    def aux_logits(self, enc):
        return self.decoder(enc["g"])  # (B, S, S)
