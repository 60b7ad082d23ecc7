"""NPField-GPT: a causal Transformer predicting the whole horizon in one pass.

Sequence (length 11 + H): eleven context tokens (map, footprint, x_dyn, y_dyn, sin and
cos of the obstacle heading, query x, y, sin and cos of the query heading, and a
relative-coordinate fusion token), then H learnable query vectors. The potentials are
read by a linear head at the H query positions. Documented additions: the map token
also carries the map features sampled at the footprint probes (see EncoderConfig), and
the x / y tokens carry Fourier features of the coordinate, both needed for sharp fields
at 0.1 m. ``query_jacobian`` is the same pass in forward mode (value + 3 tangents through
LayerNorm, causal attention and the MLPs), cheaper than H reverse passes.

Speed input (``speed_input``): the obstacle's speed enters the fusion token, as (v - v_ref)
and the speed offsets of every step (:func:`speed_offsets`), through a zero-initialised
layer added to the fusion MLP's first. Not as a twelfth context token: every later token's
attention would then see one more key, so the reference-speed behaviour of a grown
checkpoint would not be kept exactly, and each query would cost one more token.

Walker potential offsets (``speed_potentials``, :func:`speed_potentials`): step k's two
offsets enter query token k (a zero-initialised linear map added to its learned vector)
and, through zero-initialised gains, its logit directly, as in DynamicMLP's heads.
"""

import math
from dataclasses import dataclass, field

import torch
import torch.nn as nn
import torch.nn.functional as F

from npfield_ros1.models.base import PotentialModel
from npfield_ros1.models.encoders import EncoderConfig, OccupancyDecoder
from npfield_ros1.models.features import WalkerBox, obstacle_features, obstacle_speed, speed_offsets, speed_potentials
from npfield_ros1.models.jacobians import (
    probe_features_dual, sequential_dual, sigmoid_dual, speed_offsets_dual, speed_potentials_dual,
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
    speed_input: bool = True  # the obstacle's speed is an input (checkpoints from before: False)
    speed_ref: float = 0.3  # m/s where the speed inputs vanish: the paper's walker, the old behaviour
    dt: float = 0.5  # s between horizon steps (the dataset's), for the speed offsets
    # The walker's potential offsets into the query tokens and logits (checkpoints from
    # before: False); they need the speed input.
    speed_potentials: bool = True
    walker: WalkerBox = field(default_factory=WalkerBox)  # the dataset's walker (training sets it from the dataset)

    def __post_init__(self):
        if self.speed_potentials and not self.speed_input:
            raise ValueError("speed_potentials needs speed_input")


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

    def forward_at(self, x, rows):  # (N, T, d), (N,) -> (N, d)
        """The block's output at one row of each sequence (row ``rows[n]`` of sequence n):
        keys and values of every row, but the query, projection and MLP of that row only."""
        n, t, d = x.shape
        q, k, v = self.qkv(self.ln1(x)).split(d, dim=2)  # (N, T, d)
        pick = torch.arange(n, device=x.device)
        q = q[pick, rows][:, None]  # (N, 1, d)
        q, k, v = (z.reshape(n, -1, self.n_head, d // self.n_head).transpose(1, 2) for z in (q, k, v))  # (N, nh, T|1, hd)
        causal = torch.arange(t, device=x.device)[None, :] <= rows[:, None]  # (N, T): what that row sees
        y = F.scaled_dot_product_attention(q, k, v, attn_mask=causal[:, None, None, :])  # (N, nh, 1, hd)
        xr = x[pick, rows] + self.proj(y.reshape(n, d))
        return xr + self.mlp(self.ln2(xr))


def _fusion_input(x, y, s, c, ob):
    """Fusion token input (B, Q, 12): robot (x, y, sin, cos), obstacle features (4), their
    offset (dx, dy) and the offset in the obstacle's heading frame; coordinates in [-1, 1]."""
    dx, dy = x - ob[..., 0:1], y - ob[..., 1:2]
    rot_x = ob[..., 3:4] * dx + ob[..., 2:3] * dy
    rot_y = -ob[..., 2:3] * dx + ob[..., 3:4] * dy
    return torch.cat([x, y, s, c, ob, dx, dy, rot_x, rot_y], -1)


def layernorm_dual(ln: nn.LayerNorm, v, t):
    """v (N, T, d), t (N, 3, T, d) through a LayerNorm."""
    mu = v.mean(-1, keepdim=True)
    xc = v - mu
    rstd = torch.rsqrt((xc * xc).mean(-1, keepdim=True) + ln.eps)  # (N, T, 1)
    xh = xc * rstd
    dxc = t - t.mean(-1, keepdim=True)
    dxh = rstd.unsqueeze(1) * (dxc - xh.unsqueeze(1) * (dxc * xh.unsqueeze(1)).mean(-1, keepdim=True))
    return xh * ln.weight + ln.bias, dxh * ln.weight


def _block_dual(blk: "Block", x, tx):
    """One Block on a dual: x (N, T, d), tx (N, 3, T, d). Causal softmax attention with its
    tangent dA = A * (dS - sum(A * dS))."""
    n, t_len, d = x.shape
    nh, hd = blk.n_head, d // blk.n_head
    h, th = layernorm_dual(blk.ln1, x, tx)
    qkv, tqkv = blk.qkv(h), th @ blk.qkv.weight.T
    q, k, v = (z.view(n, t_len, nh, hd).transpose(1, 2) for z in qkv.split(d, dim=2))  # (N, nh, T, hd)
    tq, tk, tv = (z.reshape(n, 3, t_len, nh, hd).transpose(2, 3) for z in tqkv.split(d, dim=3))  # (N, 3, nh, T, hd)
    scale = 1.0 / math.sqrt(hd)
    mask = torch.ones(t_len, t_len, dtype=torch.bool, device=x.device).triu(1)
    a = torch.softmax((q @ k.transpose(-1, -2) * scale).masked_fill(mask, float("-inf")), -1)  # (N, nh, T, T)
    ds = (tq @ k.unsqueeze(1).transpose(-1, -2) + q.unsqueeze(1) @ tk.transpose(-1, -2)) * scale  # (N, 3, nh, T, T)
    a1 = a.unsqueeze(1)
    da = a1 * (ds - (a1 * ds).sum(-1, keepdim=True))
    y = (a @ v).transpose(1, 2).reshape(n, t_len, d)
    ty = (da @ v.unsqueeze(1) + a1 @ tv).transpose(2, 3).reshape(n, 3, t_len, d)
    x, tx = x + blk.proj(y), tx + ty @ blk.proj.weight.T
    h, th = layernorm_dual(blk.ln2, x, tx)
    h, th = sequential_dual(blk.mlp, h, th, axis=1)
    return x + h, tx + th


class GPT(PotentialModel):
    variant = "gpt"
    dynamic = True
    stage_jacobian = "reverse"  # how the inference API differentiates pose k at step k (README, inference)

    def __init__(self, cfg: GPTConfig):
        super().__init__(cfg)
        e, d = cfg.encoder, cfg.d_model
        self.tok_map = nn.Linear(e.map_embed, d)
        self.tok_local = nn.Linear(e.probe_width(), d)
        self.tok_fp = nn.Linear(e.fp_embed, d)
        self.tok_scalar = nn.ModuleList([nn.Linear(1, d) for _ in range(4)])  # x_dyn, y_dyn, sin, cos (obstacle)
        n_coord = 1 + 2 * e.fourier
        self.tok_x, self.tok_y = nn.Linear(n_coord, d), nn.Linear(n_coord, d)
        self.tok_sin, self.tok_cos = nn.Linear(1, d), nn.Linear(1, d)
        # Fusion token: robot and obstacle coordinates plus deltas, with trainable gains.
        self.fusion_gain = nn.Parameter(torch.ones(12))
        self.fusion = nn.Sequential(nn.Linear(12, d), nn.GELU(), nn.Linear(d, d))
        if cfg.speed_input:  # (v - v_ref) and H speed offsets into the fusion MLP's first layer
            self.fusion_speed = nn.Linear(1 + cfg.horizon, d, bias=False)
            nn.init.zeros_(self.fusion_speed.weight)
        self._times = [cfg.dt * (k + 1) for k in range(cfg.horizon)]
        if cfg.speed_potentials:  # step k's potential offsets into query token k, and into its logit
            self.query_pot = nn.Linear(2, d, bias=False)
            nn.init.zeros_(self.query_pot.weight)
            self.out_pot = nn.Parameter(torch.zeros(cfg.horizon, 2))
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

    def _potential_args(self, poses, obstacle):
        c = self.cfg
        return poses, obstacle, self.probe_mat, self._times, c.speed_ref, c.walker, c.encoder.resolution, self.window

    def _potentials(self, poses, obstacle):
        """The walker's potential offsets (B, Q, H, 2) (:func:`speed_potentials`) or None."""
        if not self.cfg.speed_potentials:
            return None
        return speed_potentials(*self._potential_args(poses, obstacle))[0]

    def _sequence(self, enc, poses, obstacle, pot=None):
        """poses (B, Q, 3), obstacle (B, 3|4) at k = 0 [, potential offsets (B, Q, H, 2)] ->
        the input sequences (B * Q, 11 + H, d)."""
        b, q, _ = poses.shape
        scale = 2.0 / self.window
        ob = obstacle_features(obstacle[:, :3], self.window)[:, None, :].expand(b, q, 4)  # (B, Q, 4)
        x, y = poses[..., 0:1] * scale - 1.0, poses[..., 1:2] * scale - 1.0
        s, c = torch.sin(poses[..., 2:3]), torch.cos(poses[..., 2:3])
        local = self.probe(enc, poses)  # (B, Q, K*(C+1))
        fusion_in = _fusion_input(x, y, s, c, ob) * self.fusion_gain  # (B, Q, 12)
        tokens = [
            self.tok_map(enc["g"])[:, None, :] + self.tok_local(local),  # (1) map
            self.tok_fp(enc["fp"])[:, None, :].expand(b, q, -1),  # (2) footprint
        ]
        tokens += [lin(ob[..., i:i + 1]) for i, lin in enumerate(self.tok_scalar)]  # (3)-(6)
        tokens += [self.tok_x(self._coord(x)), self.tok_y(self._coord(y)), self.tok_sin(s), self.tok_cos(c)]  # (7)-(10)
        z = self.fusion[0](fusion_in)
        if self.cfg.speed_input:
            z = z + self.fusion_speed(self._speed_inputs(poses, obstacle)[0])
        tokens.append(self.fusion[2](self.fusion[1](z)))  # (11)
        ctx = torch.stack(tokens, dim=2)  # (B, Q, 11, d)
        qv = self.queries[None, None].expand(b, q, -1, -1)  # (B, Q, H, d)
        if pot is not None:
            qv = qv + self.query_pot(pot)
        h = torch.cat([ctx, qv], dim=2) + self.pos  # (B, Q, 11 + H, d)
        return h.reshape(b * q, h.shape[2], -1)

    def query(self, enc, poses, obstacle):
        """poses (B, Q, 3), obstacle (B, 3) at k = 0 -> (B, Q, H) potentials."""
        b, q, _ = poses.shape
        pot = self._potentials(poses, obstacle)
        h = self._sequence(enc, poses, obstacle, pot)  # (B * Q, T, d)
        for blk in self.blocks:
            h = blk(h)
        h = self.ln_f(h)
        self._last_ctx = h[:, N_CONTEXT - 1].reshape(b, q, -1)  # hidden at the last context token
        logit = self.head(h[:, N_CONTEXT:]).reshape(b, q, -1)  # (B, Q, H)
        return torch.sigmoid(logit if pot is None else logit + (pot * self.out_pot).sum(-1))

    def query_stage(self, enc, poses, obstacle):
        """poses (B, H, 3), pose k at step k -> (B, H): the diagonal of :meth:`query`, with
        the last block evaluated at the one query row read (step k of pose k)."""
        b, n, _ = poses.shape
        pot = self._potentials(poses, obstacle)  # (B, H, H, 2)
        h = self._sequence(enc, poses, obstacle, pot)  # (B * H, T, d)
        for blk in self.blocks[:-1]:
            h = blk(h)
        rows = N_CONTEXT + torch.arange(n, device=h.device).repeat(b)  # (B * H,)
        h = self.ln_f(self.blocks[-1].forward_at(h, rows))  # (B * H, d)
        logit = self.head(h).reshape(b, n)
        if pot is not None:  # step k's offsets of pose k
            logit = logit + (torch.diagonal(pot, dim1=1, dim2=2).transpose(1, 2) * self.out_pot).sum(-1)
        return torch.sigmoid(logit)

    def _speed_inputs(self, poses, obstacle, dual: bool = False):
        """The fusion token's speed inputs (B, Q, 1 + H): (v - v_ref), then the speed offsets
        of steps 1..H [and their tangents (B, Q, 3, 1 + H)]."""
        b, q, _ = poses.shape
        dv = (obstacle_speed(obstacle, self.cfg.speed_ref) - self.cfg.speed_ref)[:, None, :].expand(b, q, 1)
        if not dual:
            return torch.cat([dv, speed_offsets(poses, obstacle, self._times, self.cfg.speed_ref)[0]], -1), None
        off, t_off = speed_offsets_dual(poses, obstacle, self._times, self.cfg.speed_ref)
        return torch.cat([dv, off], -1), torch.cat([t_off.new_zeros(b, q, 3, 1), t_off], -1)

    def query_jacobian(self, enc, poses, obstacle):
        """:meth:`query` and its exact Jacobian by forward mode: (B, Q, H), (B, Q, H, 3)."""
        b, q, _ = poses.shape
        d, e = self.cfg.d_model, self.cfg.encoder
        scale = 2.0 / self.window
        ob = obstacle_features(obstacle[:, :3], self.window)[:, None, :].expand(b, q, 4)  # (B, Q, 4)
        x, y = poses[..., 0:1] * scale - 1.0, poses[..., 1:2] * scale - 1.0
        s, c = torch.sin(poses[..., 2:3]), torch.cos(poses[..., 2:3])
        zero = torch.zeros_like(x)

        def lin(layer, v, t):  # (B, Q, n), (B, Q, 3, n)
            return layer(v), t @ layer.weight.T

        def const(v):  # (B or 1, 1 or Q, d) -> (B, Q, d), zero tangent
            v = v.expand(b, q, d)
            return v, v.new_zeros(b, q, 3, d)

        def coord(v, axis):  # _coord of the x (axis 0) or y (axis 1) coordinate as a dual
            ders = [torch.full_like(v, scale)]
            for k in range(e.fourier):
                f = math.pi * 2 ** k
                ders += [torch.cos(v * f) * (f * scale), -torch.sin(v * f) * (f * scale)]
            dv = torch.cat(ders, -1)
            tan = [dv if i == axis else torch.zeros_like(dv) for i in range(3)]
            return self._coord(v), torch.stack(tan, 2)

        lv, lt = probe_features_dual(enc, poses, self.probe_mat, self.window)
        m_v, m_t = lin(self.tok_local, lv, lt)
        tokens = [(m_v + self.tok_map(enc["g"])[:, None, :], m_t), const(self.tok_fp(enc["fp"])[:, None, :])]
        tokens += [const(layer(ob[..., i:i + 1])) for i, layer in enumerate(self.tok_scalar)]
        tokens += [lin(self.tok_x, *coord(x, 0)), lin(self.tok_y, *coord(y, 1)),
                   lin(self.tok_sin, s, torch.stack([zero, zero, c], 2)), lin(self.tok_cos, c, torch.stack([zero, zero, -s], 2))]
        fusion_in = _fusion_input(x, y, s, c, ob)  # (B, Q, 12)
        sc = torch.full_like(x, scale)
        z4 = torch.zeros(b, q, 4, dtype=x.dtype, device=x.device)
        f_x = torch.cat([sc, zero, zero, zero, z4, sc, zero, ob[..., 3:4] * sc, -ob[..., 2:3] * sc], -1)
        f_y = torch.cat([zero, sc, zero, zero, z4, zero, sc, ob[..., 2:3] * sc, ob[..., 3:4] * sc], -1)
        f_t = torch.cat([zero, zero, c, -s, z4, zero, zero, zero, zero], -1)
        zv, zt = lin(self.fusion[0], fusion_in * self.fusion_gain, torch.stack([f_x, f_y, f_t], 2) * self.fusion_gain)
        if self.cfg.speed_input:
            sv, st = self._speed_inputs(poses, obstacle, dual=True)
            zv, zt = zv + self.fusion_speed(sv), zt + st @ self.fusion_speed.weight.T
        tokens.append(sequential_dual(self.fusion[1:], zv, zt))
        n_q = self.cfg.horizon
        qv, qt = self.queries[None, None].expand(b, q, n_q, d), x.new_zeros(b, q, 3, n_q, d)
        pot = None
        if self.cfg.speed_potentials:
            pot = speed_potentials_dual(*self._potential_args(poses, obstacle))  # (B, Q, H, 2), (B, Q, 3, H, 2)
            qv, qt = qv + self.query_pot(pot[0]), pot[1] @ self.query_pot.weight.T
        hv = torch.cat([torch.stack([tv for tv, _ in tokens], 2), qv], 2) + self.pos  # (B, Q, T, d)
        ht = torch.cat([torch.stack([tt for _, tt in tokens], 3), qt], 3)  # (B, Q, 3, T, d)
        hv, ht = hv.reshape(b * q, -1, d), ht.reshape(b * q, 3, -1, d)
        for blk in self.blocks:
            hv, ht = _block_dual(blk, hv, ht)
        hv, ht = layernorm_dual(self.ln_f, hv, ht)
        logit = self.head(hv[:, N_CONTEXT:])[..., 0].reshape(b, q, n_q)  # (B, Q, H)
        t_logit = (ht[:, :, N_CONTEXT:] @ self.head.weight.T)[..., 0].reshape(b, q, 3, n_q)
        if pot is not None:
            logit, t_logit = logit + (pot[0] * self.out_pot).sum(-1), t_logit + (pot[1] * self.out_pot).sum(-1)
        return sigmoid_dual(logit, t_logit)

    def aux_logits(self, enc):
        """Occupancy from the last context token's hidden state (mean over the frame's queries)."""
        if self._last_ctx is None:
            raise RuntimeError("GPT.aux_logits needs a preceding query() call")
        return self.decoder(self._last_ctx.mean(dim=1))
