"""NPField-GPT: a causal Transformer predicting the whole horizon in one pass.

Sequence (length 11 + H): eleven context tokens (map, footprint, x_dyn, y_dyn, sin and
cos of the obstacle heading, query x, y, sin and cos of the query heading, and a
relative-coordinate fusion token), then H learnable query vectors. The potentials are
read by a linear head at the H query positions. Documented additions: the map token
also carries the map feature sampled at the query position, and the x / y tokens carry
Fourier features of the coordinate, both needed for sharp fields at 0.1 m.
"""

import math
from dataclasses import dataclass, field

import torch
import torch.nn as nn
import torch.nn.functional as F

from npfield_ros1.models.common import (
    EncoderConfig, PotentialModel, OccupancyDecoder, obstacle_features, sample_local,
)

N_CONTEXT = 11


@dataclass
class GPTConfig:
    encoder: EncoderConfig = field(default_factory=EncoderConfig)
    d_model: int = 96  # CPU default; the paper's 576 is kept as config/models/gpt_paper.yaml
    n_layer: int = 2  # paper: 4
    n_head: int = 4  # paper: 4
    dropout: float = 0.0  # the dataset is large and noise-free
    horizon: int = 10  # H query vectors


class Block(nn.Module):
    def __init__(self, d: int, n_head: int, dropout: float):
        super().__init__()
        self.ln1 = nn.LayerNorm(d)
        self.qkv = nn.Linear(d, 3 * d)
        self.proj = nn.Linear(d, d)
        self.ln2 = nn.LayerNorm(d)
        self.mlp = nn.Sequential(nn.Linear(d, 4 * d), nn.GELU(), nn.Linear(4 * d, d))
        self.n_head, self.dropout = n_head, dropout

    def forward(self, x):  # (B, T, d)
        b, t, d = x.shape
        q, k, v = self.qkv(self.ln1(x)).split(d, dim=2)
        q, k, v = (z.view(b, t, self.n_head, d // self.n_head).transpose(1, 2) for z in (q, k, v))  # (B, nh, T, hd)
        y = F.scaled_dot_product_attention(q, k, v, is_causal=True, dropout_p=self.dropout if self.training else 0.0)
        x = x + self.proj(y.transpose(1, 2).reshape(b, t, d))
        return x + self.mlp(self.ln2(x))


class GPT(PotentialModel):
    variant = "gpt"
    dynamic = True
    batched_jacobian = True  # all-steps Jacobian: 1 forward, H vmapped backwards (20 % faster, measured)

    def __init__(self, cfg: GPTConfig):
        super().__init__(cfg)
        e, d = cfg.encoder, cfg.d_model
        self.tok_map = nn.Linear(e.map_embed, d)
        self.tok_local = nn.Linear(e.channels, d)
        self.tok_fp = nn.Linear(e.fp_embed, d)
        self.tok_scalar = nn.ModuleList([nn.Linear(1, d) for _ in range(4)])  # x_dyn, y_dyn, sin, cos (obstacle)
        n_coord = 1 + 2 * e.fourier
        self.tok_x, self.tok_y = nn.Linear(n_coord, d), nn.Linear(n_coord, d)
        self.tok_sin, self.tok_cos = nn.Linear(1, d), nn.Linear(1, d)
        # Fusion token: robot and obstacle coordinates plus deltas, with trainable gains.
        self.fusion_gain = nn.Parameter(torch.ones(12))
        self.fusion = nn.Sequential(nn.Linear(12, d), nn.GELU(), nn.Linear(d, d))
        self.queries = nn.Parameter(torch.randn(cfg.horizon, d) * 0.02)
        self.pos = nn.Parameter(torch.randn(N_CONTEXT + cfg.horizon, d) * 0.02)
        self.blocks = nn.ModuleList([Block(d, cfg.n_head, cfg.dropout) for _ in range(cfg.n_layer)])
        self.ln_f = nn.LayerNorm(d)
        self.head = nn.Linear(d, 1)
        self.decoder = OccupancyDecoder(d, e.submap_size)
        self._last_ctx = None

    def _coord(self, v):  # (B, Q, 1) normalised coordinate -> (B, Q, 1 + 2*fourier)
        feats = [v]
        for k in range(self.cfg.encoder.fourier):
            feats += [torch.sin(v * math.pi * 2 ** k), torch.cos(v * math.pi * 2 ** k)]
        return torch.cat(feats, -1)

    def query(self, enc, poses, obstacle):
        """poses (B, Q, 3), obstacle (B, 3) at k = 0 -> (B, Q, H) potentials."""
        b, q, _ = poses.shape
        scale = 2.0 / self.window
        ob = obstacle_features(obstacle, self.window)[:, None, :].expand(b, q, 4)  # (B, Q, 4)
        x, y = poses[..., 0:1] * scale - 1.0, poses[..., 1:2] * scale - 1.0
        s, c = torch.sin(poses[..., 2:3]), torch.cos(poses[..., 2:3])
        local = sample_local(enc["fmap"], poses[..., :2], self.window)  # (B, Q, C)
        dx, dy = x - ob[..., 0:1], y - ob[..., 1:2]
        rot_x = ob[..., 3:4] * dx + ob[..., 2:3] * dy  # offset in the obstacle's heading frame
        rot_y = -ob[..., 2:3] * dx + ob[..., 3:4] * dy
        fusion_in = torch.cat([x, y, s, c, ob, dx, dy, rot_x, rot_y], -1) * self.fusion_gain  # (B, Q, 12)
        tokens = [
            self.tok_map(enc["g"])[:, None, :] + self.tok_local(local),  # (1) map
            self.tok_fp(enc["fp"])[:, None, :].expand(b, q, -1),  # (2) footprint
        ]
        tokens += [lin(ob[..., i:i + 1]) for i, lin in enumerate(self.tok_scalar)]  # (3)-(6)
        tokens += [self.tok_x(self._coord(x)), self.tok_y(self._coord(y)), self.tok_sin(s), self.tok_cos(c)]  # (7)-(10)
        tokens.append(self.fusion(fusion_in))  # (11)
        ctx = torch.stack(tokens, dim=2)  # (B, Q, 11, d)
        qv = self.queries[None, None].expand(b, q, -1, -1)  # (B, Q, H, d)
        h = torch.cat([ctx, qv], dim=2) + self.pos  # (B, Q, 11 + H, d)
        h = h.reshape(b * q, h.shape[2], -1)
        for blk in self.blocks:
            h = blk(h)
        h = self.ln_f(h)
        self._last_ctx = h[:, N_CONTEXT - 1].reshape(b, q, -1)  # hidden at the last context token
        return torch.sigmoid(self.head(h[:, N_CONTEXT:]).reshape(b, q, -1))  # (B, Q, H)

    def aux_logits(self, enc):
        """Occupancy from the last context token's hidden state (mean over the frame's queries)."""
        if self._last_ctx is None:
            raise RuntimeError("GPT.aux_logits needs a preceding query() call")
        return self.decoder(self._last_ctx.mean(dim=1))
