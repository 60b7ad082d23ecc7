"""Parts shared by the three variants: map and footprint encoders, occupancy decoder,
query features, the weighted potential loss.

Coordinates: poses and obstacle states are in the sub-map frame (``_local``): x, y in
metres from the window's lower-left corner, 0..S*res; headings in radians.
"""

import math
from dataclasses import dataclass
from typing import Tuple

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

from npfield_ros1.models.errors import ModelError
from npfield_ros1.potential import occupancy_mask, sdf_cells


@dataclass
class EncoderConfig:
    """Map/footprint encoders shared by all variants."""

    submap_size: int = 50  # cells per side of the input window
    resolution: float = 0.1  # m per cell
    channels: int = 48  # CNN width at the attention stage (13 x 13 tokens)
    attn_heads: int = 4  # spatial self-attention heads
    map_embed: int = 128  # global map embedding width
    fp_embed: int = 32  # footprint embedding width
    fourier: int = 4  # octaves of Fourier features of (x, y): sharp fields need high frequencies
    # The CNN also sees the sub-map's distance transform (one OpenCV call per frame): a
    # 13 x 13 feature map cannot rebuild distances to 0.1 m, which near-obstacle accuracy needs.
    sdf_input: bool = True
    # Probe points [m, base_link] where the heads sample the map features (and the full-
    # resolution distance transform): a grid spanning both Husky footprints, rotated with
    # the pose, so a head sees what lies under each part of the footprint, not only the centre.
    probe_x: Tuple[float, ...] = (-0.45, 0.0, 0.45, 0.9)
    probe_y: Tuple[float, ...] = (-0.3, 0.0, 0.3)

    def __post_init__(self):
        if not self.probe_x or not self.probe_y:
            raise ModelError("encoder.probe_x and probe_y need at least one offset each (0.0 = the pose itself)")

    @property
    def n_probes(self) -> int:
        return len(self.probe_x) * len(self.probe_y)

    def probe_width(self) -> int:
        """Features per query from the probes: C map channels (+1 distance) at each probe."""
        return self.n_probes * (self.channels + int(self.sdf_input))


# Obstacle state the dynamic variants get when a scene has no moving obstacle: far outside
# the window, where it influences nothing. Trained on the dataset's static frames.
NO_OBSTACLE = (-5.0, -5.0, 0.0)


SDF_CLIP = (-5.0, 30.0)  # cells: beyond 3 m the potential is flat; inside walls only the sign matters


def grid_channels(grid: torch.Tensor) -> torch.Tensor:
    """(B, S, S) int8 occupancy values -> (B, 2, S, S) float: occupied, unknown."""
    g = grid.to(torch.int16)
    return torch.stack([(g >= 50).float(), (g < 0).float()], dim=1)


def distance_channel(grid: torch.Tensor) -> torch.Tensor:
    """(B, S, S) int8 occupancy -> (B, 1, S, S) clipped signed distance [10 cells = 1].

    The reference potential's own SDF (unknown counts as occupied), computed with OpenCV
    on the CPU: the grid is an input, never differentiated, so leaving torch is harmless.
    """
    g = grid.detach().cpu().numpy()
    out = np.stack([sdf_cells(occupancy_mask(f, True, 50)) for f in g])  # (B, S, S) cells, +inf if empty
    out = np.clip(out, *SDF_CLIP) / 10.0
    return torch.from_numpy(out.astype(np.float32)).unsqueeze(1).to(grid.device)


class MapEncoder(nn.Module):
    """CNN over the sub-map, then spatial self-attention over its 13 x 13 feature map.

    Returns the attended feature map (B, C, 13, 13) (sampled at query positions by the
    heads) and a global embedding (B, map_embed).
    """

    def __init__(self, cfg: EncoderConfig):
        super().__init__()
        c = cfg.channels
        self.sdf_input = cfg.sdf_input
        self.cnn = nn.Sequential(
            nn.Conv2d(2 + int(cfg.sdf_input), c // 2, 3, padding=1), nn.GELU(),
            nn.Conv2d(c // 2, c, 3, stride=2, padding=1), nn.GELU(),  # 25 x 25
            nn.Conv2d(c, c, 3, stride=2, padding=1), nn.GELU(),  # 13 x 13
            nn.Conv2d(c, c, 3, padding=1), nn.GELU(),  # widens the receptive field to ~2 m at low cost
        )
        side = (cfg.submap_size + 3) // 4
        self.pos = nn.Parameter(torch.zeros(1, side * side, c))
        self.ln1 = nn.LayerNorm(c)
        self.attn = nn.MultiheadAttention(c, cfg.attn_heads, batch_first=True)
        self.ln2 = nn.LayerNorm(c)
        self.mlp = nn.Sequential(nn.Linear(c, 2 * c), nn.GELU(), nn.Linear(2 * c, c))
        self.proj = nn.Linear(c, cfg.map_embed)
        nn.init.normal_(self.pos, std=0.02)

    def forward(self, grid: torch.Tensor):
        """grid (B, S, S) -> feature map (B, C, s, s), embedding (B, E), distance (B, 1, S, S) or None."""
        x = grid_channels(grid)  # (B, 2, S, S)
        sdf = distance_channel(grid) if self.sdf_input else None
        if sdf is not None:
            x = torch.cat([x, sdf], dim=1)
        # oneDNN's convolutions run 1.3x faster on channels-last input (2.9 -> 2.1 ms for ten
        # frames, measured); the values are the same up to float rounding.
        f = self.cnn(x.contiguous(memory_format=torch.channels_last))  # (B, C, s, s)
        b, c, s, _ = f.shape
        t = f.flatten(2).transpose(1, 2) + self.pos  # (B, s*s, C)
        h = self.ln1(t)
        t = t + self.attn(h, h, h, need_weights=False)[0]
        t = t + self.mlp(self.ln2(t))
        fmap = t.transpose(1, 2).reshape(b, c, s, s)  # (B, C, s, s)
        return fmap, self.proj(t.mean(dim=1)), sdf


class FootprintEncoder(nn.Module):
    """The 50 x 50 footprint image (robot at the centre) -> (B, fp_embed)."""

    def __init__(self, cfg: EncoderConfig):
        super().__init__()
        self.net = nn.Sequential(
            nn.Conv2d(1, 8, 5, stride=2, padding=2), nn.GELU(),  # 25
            nn.Conv2d(8, 16, 5, stride=2, padding=2), nn.GELU(),  # 13
            nn.AdaptiveAvgPool2d(4), nn.Flatten(), nn.Linear(16 * 16, cfg.fp_embed),
        )

    def forward(self, img: torch.Tensor) -> torch.Tensor:
        return self.net(img.float().unsqueeze(1))  # (B, fp_embed)


class OccupancyDecoder(nn.Module):
    """Training-only auxiliary head: the embedding back to (B, S, S) occupancy logits."""

    def __init__(self, embed: int, submap_size: int):
        super().__init__()
        self.size = submap_size
        self.fc = nn.Linear(embed, 32 * 7 * 7)
        self.up = nn.Sequential(
            nn.ConvTranspose2d(32, 16, 4, stride=2, padding=1), nn.GELU(),  # 14
            nn.ConvTranspose2d(16, 8, 4, stride=2, padding=1), nn.GELU(),  # 28
            nn.ConvTranspose2d(8, 1, 4, stride=2, padding=1),  # 56
        )

    def forward(self, emb: torch.Tensor) -> torch.Tensor:
        x = self.up(self.fc(emb).view(-1, 32, 7, 7))
        return x[:, 0, : self.size, : self.size]  # (B, S, S) logits


def map_loss(logits: torch.Tensor, grid: torch.Tensor) -> torch.Tensor:
    """Cross-entropy of the occupancy reconstruction (unknown counts as occupied)."""
    target = ((grid.to(torch.int16) >= 50) | (grid.to(torch.int16) < 0)).float()
    return F.binary_cross_entropy_with_logits(logits, target)


def potential_loss(pred: torch.Tensor, target: torch.Tensor, dist: torch.Tensor, alpha: float, sigma: float):
    """Weighted MSE: mean of (1 + alpha exp(-(d/sigma)^2 / 2)) (yhat - y)^2; all (B, H)."""
    w = 1.0 + alpha * torch.exp(-0.5 * (dist / sigma) ** 2)
    return (w * (pred - target) ** 2).mean()


def fourier_angles(xy: torch.Tensor, octaves: int):
    """(..., 2) scaled coordinates -> angles xy * pi 2^k (..., K, 2) and the factors (K, 1):
    all octaves in one tensor, so one sin and one cos call cover them (per-op overhead
    dominates at inference batch sizes)."""
    f = xy.new_tensor([math.pi * 2 ** k for k in range(octaves)]).unsqueeze(-1)
    return xy.unsqueeze(-2) * f, f


def pose_features(poses: torch.Tensor, window_m: float, octaves: int) -> torch.Tensor:
    """(..., 3) poses -> (..., 4 + 4*octaves): x, y scaled to [-1, 1], sin, cos, Fourier(x, y)."""
    xy = poses[..., :2] * (2.0 / window_m) - 1.0
    th = poses[..., 2:3]
    feats = [xy, torch.sin(th), torch.cos(th)]
    if octaves:  # order per octave k: sin(x), sin(y), cos(x), cos(y)
        a, _ = fourier_angles(xy, octaves)  # (..., K, 2)
        feats.append(torch.stack([torch.sin(a), torch.cos(a)], -2).flatten(-3))  # (..., 4K)
    return torch.cat(feats, dim=-1)


def obstacle_features(obs: torch.Tensor, window_m: float) -> torch.Tensor:
    """(..., 3) obstacle (x, y, heading) -> (..., 4): x, y scaled to [-1, 1], sin, cos."""
    return torch.cat([obs[..., :2] * (2.0 / window_m) - 1.0, torch.sin(obs[..., 2:3]), torch.cos(obs[..., 2:3])], -1)


def sample_local(fmap: torch.Tensor, xy: torch.Tensor, window_m: float) -> torch.Tensor:
    """Bilinear sample of the feature map at query positions.

    fmap: (B, C, s, s); xy: (B, Q, 2) metres. Returns (B, Q, C). Differentiable in xy,
    which is how the exact Jacobian of the potential reaches the map features.
    """
    g = (xy * (2.0 / window_m) - 1.0).unsqueeze(1)  # (B, 1, Q, 2) in grid_sample's [-1, 1]
    out = F.grid_sample(fmap, g, mode="bilinear", padding_mode="border", align_corners=False)
    return out[:, :, 0].transpose(1, 2)  # (B, Q, C)


def probe_matrix(offsets: torch.Tensor) -> torch.Tensor:
    """Probe offsets (K, 2) [m, base_link] -> (4, 2K): probe k's position is
    ``[x, y, cos th, sin th] @ M[:, 2k:2k+2]``, so all probes of all poses are one matmul
    (and their derivatives another) instead of a dozen small ops."""
    ox, oy = offsets[:, 0], offsets[:, 1]
    one, zero = torch.ones_like(ox), torch.zeros_like(ox)
    px = torch.stack([one, zero, ox, -oy])  # x_k = x + cos * ox - sin * oy
    py = torch.stack([zero, one, oy, ox])  # y_k = y + cos * oy + sin * ox
    return torch.stack([px, py], -1).reshape(4, -1)  # (4, 2K), columns (x_k, y_k) per probe


def pose_basis(poses: torch.Tensor) -> torch.Tensor:
    """(B, Q, 3) poses -> (B, Q, 4) [x, y, cos th, sin th], what probe positions are linear in."""
    return torch.cat([poses[..., :2], torch.cos(poses[..., 2:3]), torch.sin(poses[..., 2:3])], -1)


def probe_points(poses: torch.Tensor, probe_mat: torch.Tensor) -> torch.Tensor:
    """Probe positions of each pose: poses (B, Q, 3) [m, rad], ``probe_mat`` from
    :func:`probe_matrix` -> (B, Q, K, 2) sub-map frame [m]. Differentiable in the heading,
    so the Jacobian's theta column sees the footprint sweep."""
    return (pose_basis(poses) @ probe_mat).unflatten(-1, (-1, 2))


def probe_features(enc, poses: torch.Tensor, probe_mat: torch.Tensor, window_m: float) -> torch.Tensor:
    """Map features under the footprint: (B, Q, K * (C [+ 1])) from the encoding ``enc``.

    Each probe samples the attended feature map (C channels, ~0.4 m cells) and, when the
    encoder has it, the full-resolution distance transform (1 channel, 0.1 m cells).
    """
    b, q, _ = poses.shape
    pts = probe_points(poses, probe_mat).reshape(b, -1, 2)  # (B, Q*K, 2)
    feats = [sample_local(enc["fmap"], pts, window_m)]  # (B, Q*K, C)
    if enc.get("sdf") is not None:
        feats.append(sample_local(enc["sdf"], pts, window_m))  # (B, Q*K, 1)
    return torch.cat(feats, -1).reshape(b, q, -1)


# -- Forward-mode Jacobians -------------------------------------------------------------
# DynamicMLP's and GPT's exact Jacobian w.r.t. the pose is propagated forward by hand: a
# "dual" is (value (B, Q, *F), tangent (B, Q, 3, *F)), the tangent holding d/dx, d/dy,
# d/dtheta. Three input directions beat H = 10 reverse passes (measured 2x), and torch's
# own forward AD lacks grid_sample (see the README's latency table).


def gelu_and_grad(z: torch.Tensor):
    """The exact (erf) GELU that nn.GELU computes, z Phi(z), and its derivative Phi(z) +
    z phi(z), sharing Phi: nine small kernels where F.gelu plus a separate derivative took
    twelve, one of them a slow erf (per-op cost dominates at inference sizes)."""
    cdf = torch.erf(z * (1.0 / math.sqrt(2.0))).add_(1.0).mul_(0.5)  # Phi(z)
    h = z * cdf
    return h, cdf.addcmul_(z, torch.exp(z.square().mul_(-0.5)), value=1.0 / math.sqrt(2.0 * math.pi))


def sample_local_grad(fmap: torch.Tensor, xy: torch.Tensor, window_m: float):
    """What :func:`sample_local` returns, with its spatial derivatives.

    fmap (B, C, s, s) (square); xy (B, P, 2) metres -> value, d/dx, d/dy, each (B, P, C)
    (per metre). Same bilinear rule as grid_sample(align_corners=False,
    padding_mode="border"): the derivative is zero where the border clamps the coordinate.

    The derivative of a bilinear interpolant along u is the forward difference of the map
    along u, taken at the cell's left column and interpolated linearly along v: so each
    derivative is one more grid_sample, on the difference map at (floor(u), v). Three
    grid_samples cost 0.4 ms where four gathers and their blends cost 0.7 ms (P = 120,
    C = 49, measured); u and v share every coordinate op.
    """
    n = fmap.shape[-1]
    uv = xy * (n / window_m) - 0.5  # (B, P, 2) pixel coordinates
    inside = ((uv > 0) & (uv < n - 1)).to(fmap.dtype) * (n / window_m)  # d(pixel)/dm, 0 where clamped
    cell = uv.clamp(0, n - 1).floor().clamp(max=n - 2) * (2.0 / (n - 1)) + (1.0 / (n - 1) - 1.0)  # left column/row
    g = xy * (2.0 / window_m) - 1.0  # (B, P, 2) in grid_sample's [-1, 1]
    g_u = torch.cat([cell[..., :1], g[..., 1:]], -1)  # column floor(u) of the (s, s-1) difference map
    g_v = torch.cat([g[..., :1], cell[..., 1:]], -1)

    def at(m, grid):  # (B, C, h, w), (B, P, 2) -> (B, P, C)
        return F.grid_sample(m, grid.unsqueeze(1), mode="bilinear", padding_mode="border",
                             align_corners=False)[:, :, 0].transpose(1, 2)

    val = at(fmap, g)
    d_u = at(fmap[..., 1:] - fmap[..., :-1], g_u)
    d_v = at(fmap[:, :, 1:] - fmap[:, :, :-1], g_v)
    return val, d_u * inside[..., :1], d_v * inside[..., 1:]


def probe_features_dual(enc, poses: torch.Tensor, probe_mat: torch.Tensor, window_m: float):
    """:func:`probe_features` as a dual: (B, Q, K*C'), (B, Q, 3, K*C')."""
    b, q, _ = poses.shape
    basis = pose_basis(poses)  # (B, Q, 4)
    pts = (basis @ probe_mat).reshape(b, -1, 2)  # (B, Q*K, 2)
    parts = [sample_local_grad(enc["fmap"], pts, window_m)]
    if enc.get("sdf") is not None:
        parts.append(sample_local_grad(enc["sdf"], pts, window_m))
    k = probe_mat.shape[1] // 2
    val, gx, gy = (torch.cat([p[i] for p in parts], -1).reshape(b, q, k, -1) for i in range(3))  # (B, Q, K, C')
    d_basis = torch.cat([-basis[..., 3:4], basis[..., 2:3]], -1)  # d(cos, sin)/dtheta (B, Q, 2)
    d_pts = (d_basis @ probe_mat[2:]).unflatten(-1, (-1, 2))  # d(probe)/dtheta (B, Q, K, 2)
    gth = gx * d_pts[..., :1] + gy * d_pts[..., 1:]
    return val.reshape(b, q, -1), torch.stack([gx, gy, gth], 2).reshape(b, q, 3, -1)


def pose_features_dual(poses: torch.Tensor, window_m: float, octaves: int):
    """:func:`pose_features` as a dual: its value, and tangents (B, Q, 3, 4 + 4K) in the
    same feature order. Each feature depends on one coordinate, so the tangent is that
    feature's derivative placed in its coordinate's row."""
    a = 2.0 / window_m
    xy = poses[..., :2] * a - 1.0  # (B, Q, 2)
    th = poses[..., 2:3]
    eye = xy.new_tensor([[1.0, 0.0], [0.0, 1.0]])  # rows: d/dx, d/dy
    zero = torch.zeros_like(th)
    rows = [torch.cat([(eye * a).expand(*xy.shape[:-1], 2, 2), zero.new_zeros(*xy.shape[:-1], 2, 2)], -1),
            torch.cat([zero, zero, torch.cos(th), -torch.sin(th)], -1).unsqueeze(-2)]  # (B, Q, 2, 4), (B, Q, 1, 4)
    tan = torch.cat(rows, -2)  # (B, Q, 3, 4)
    if octaves:  # order per octave k: sin(x), sin(y), cos(x), cos(y)
        ang, f = fourier_angles(xy, octaves)  # (..., K, 2), (K, 1)
        d = torch.stack([torch.cos(ang), -torch.sin(ang)], -2) * (f * a).unsqueeze(-1)  # (..., K, 2 [sin, cos], 2 [x, y])
        t_f = (d.unsqueeze(-4) * eye.view(2, 1, 1, 2)).flatten(-3)  # (..., 2 [d/dx, d/dy], 4K)
        tan = torch.cat([tan, torch.cat([t_f, torch.zeros_like(t_f[..., :1, :])], -2)], -1)
    return pose_features(poses, window_m, octaves), tan


def cat_duals(duals):
    return torch.cat([d[0] for d in duals], -1), torch.cat([d[1] for d in duals], -1)


def sequential_dual(seq, v: torch.Tensor, t: torch.Tensor, axis: int = 2):
    """Push a dual through a stack of nn.Linear / nn.GELU (an nn.Sequential, nested ones
    allowed, or a list of modules); ``axis`` is where the tangent's 3 directions sit in ``t``."""
    for m in (seq.children() if isinstance(seq, nn.Module) else seq):
        if isinstance(m, nn.Sequential):
            v, t = sequential_dual(m, v, t, axis)
        elif isinstance(m, nn.Linear):
            v, t = m(v), t @ m.weight.T
        elif isinstance(m, nn.GELU):
            v, d = gelu_and_grad(v)
            t = t * d.unsqueeze(axis)
        else:
            raise TypeError("no forward-mode rule for %s" % type(m).__name__)
    return v, t


def sigmoid_dual(v: torch.Tensor, t: torch.Tensor):
    """Output layer: (B, Q, H), (B, Q, 3, H) logits -> potentials (B, Q, H), Jacobian (B, Q, H, 3)."""
    y = torch.sigmoid(v)
    return y, (t * (y * (1.0 - y)).unsqueeze(2)).transpose(2, 3)


# -- Reverse-mode Jacobians by hand -----------------------------------------------------
# StaticMLP has one output per query, so one reverse pass gives the whole Jacobian; written
# out (vector-Jacobian products, "vjp") it skips autograd's graph, which at inference batch
# sizes costs more than the arithmetic. Each vjp maps the gradient w.r.t. a function's
# output to the gradient w.r.t. the poses, (B, Q, 3).


def probe_features_vjp(enc, poses: torch.Tensor, probe_mat: torch.Tensor, window_m: float, grad: torch.Tensor):
    """Reverse of :func:`probe_features`: grad (B, Q, K * C') -> (B, Q, 3) w.r.t. the poses.

    Uses grid_sample's own backward kernel, so border clamping matches autograd exactly.
    """
    b, q, _ = poses.shape
    basis = pose_basis(poses)  # (B, Q, 4)
    grid = ((basis @ probe_mat) * (2.0 / window_m) - 1.0).reshape(b, 1, -1, 2)  # (B, 1, Q*K, 2)
    maps = [enc["fmap"]] + ([enc["sdf"]] if enc.get("sdf") is not None else [])
    g = grad.reshape(b, grid.shape[2], -1).transpose(1, 2).unsqueeze(2)  # (B, C', 1, Q*K)
    d_grid, c0 = 0.0, 0
    for m in maps:
        c = m.shape[1]
        d_grid = d_grid + torch.ops.aten.grid_sampler_2d_backward(
            g[:, c0:c0 + c].contiguous(), m, grid, 0, 1, False, [False, True])[1]  # bilinear, border
        c0 += c
    d_basis = (d_grid.reshape(b, q, -1) * (2.0 / window_m)) @ probe_mat.T  # w.r.t. [x, y, cos, sin] (B, Q, 4)
    d_th = d_basis[..., 3:4] * basis[..., 2:3] - d_basis[..., 2:3] * basis[..., 3:4]
    return torch.cat([d_basis[..., :2], d_th], -1)


def pose_features_vjp(poses: torch.Tensor, window_m: float, octaves: int, grad: torch.Tensor):
    """Reverse of :func:`pose_features`: grad (B, Q, 4 + 4K) -> (B, Q, 3) w.r.t. the poses."""
    a = 2.0 / window_m
    th = poses[..., 2:3]
    d_xy = grad[..., 0:2]  # w.r.t. the scaled (x, y)
    if octaves:
        ang, f = fourier_angles(poses[..., :2] * a - 1.0, octaves)  # (..., K, 2), (K, 1)
        gf = grad[..., 4:].unflatten(-1, (octaves, 2, 2))  # (..., K, [sin, cos], [x, y])
        d_xy = d_xy + ((gf[..., 0, :] * torch.cos(ang) - gf[..., 1, :] * torch.sin(ang)) * f).sum(-2)
    d_th = grad[..., 2:3] * torch.cos(th) - grad[..., 3:4] * torch.sin(th)
    return torch.cat([d_xy * a, d_th], -1)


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

    def probe(self, enc, poses):
        """(B, Q, 3) poses -> (B, Q, K * (C [+ 1])) features under the footprint."""
        return probe_features(enc, poses, self.probe_mat, self.window)

    def aux_logits(self, enc):
        return self.decoder(enc["g"])  # (B, S, S)
