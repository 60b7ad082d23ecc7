"""Exact Jacobians of the potentials w.r.t. the query pose (x, y, theta), written out by
hand: forward mode for DynamicMLP and GPT (H outputs per pose, three input directions),
reverse mode for StaticMLP (one output per pose). Each function mirrors one in
:mod:`npfield_ros1.models.features`; the tests hold every one to autograd.
"""

import math

import torch
import torch.nn as nn
import torch.nn.functional as F

from npfield_ros1.models.features import (
    ABSENT_J, fourier_angles, pose_basis, pose_features, speed_offsets, speed_potentials,
)


# -- Forward-mode Jacobians -------------------------------------------------------------
# DynamicMLP's and GPT's exact Jacobian w.r.t. the pose is propagated forward by hand: a
# "dual" is (value (B, Q, *F), tangent (B, Q, 3, *F)), the tangent holding d/dx, d/dy,
# d/dtheta. Three input directions beat H = 10 reverse passes, and torch's own forward AD
# lacks grid_sample (the README's inference section has the measurements).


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
    derivative is one more grid_sample, on the difference map at (floor(u), v): three
    grid_samples beat four gathers and their blends (README, latency); u and v share
    every coordinate op.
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


def speed_offsets_dual(poses: torch.Tensor, obstacle: torch.Tensor, times, v_ref: float):
    """:func:`npfield_ros1.models.features.speed_offsets` as a dual: (B, Q, T), (B, Q, 3, T);
    the predicted centres do not depend on the pose, so d/dtheta is zero."""
    val, (d_v, r_v, d_ref, r_ref) = speed_offsets(poses, obstacle, times, v_ref)
    g = d_v / r_v[..., None] - d_ref / r_ref[..., None]  # (B, Q, T, 2): d/dx, d/dy
    g = g.transpose(-1, -2)  # (B, Q, 2, T)
    return val, torch.cat([g, torch.zeros_like(g[..., :1, :])], -2)


def speed_potentials_dual(poses: torch.Tensor, obstacle: torch.Tensor, probe_mat: torch.Tensor, times, v_ref: float,
                          walker, resolution: float, window_m: float):
    """:func:`npfield_ros1.models.features.speed_potentials` as a dual: (B, Q, T, 2), (B, Q, 3, T, 2);
    the cut of the walker's box at the window does not depend on the pose."""
    val, ((q, excess, outside), d, w, j, present) = speed_potentials(
        poses, obstacle, probe_mat, times, v_ref, walker, resolution, window_m)  # both speeds stacked first
    w1, w2 = walker.w
    basis = pose_basis(poses)  # (B, Q, 4)
    d_pts = (torch.cat([-basis[..., 3:4], basis[..., 2:3]], -1) @ probe_mat[2:]).unflatten(-1, (-1, 2))  # d(probe)/dtheta (B, Q, K, 2)
    th = obstacle[:, 2]
    c, s = torch.cos(th)[:, None, None, None], torch.sin(th)[:, None, None, None]  # (B, 1, 1, 1)
    # The box distance's gradient in the walker's frame: outside, towards the nearest point;
    # inside, along the axis whose face is nearest.
    inside = (excess.max(-1, keepdim=True).values < 0).to(q.dtype)
    nearest = torch.nn.functional.one_hot(excess.argmax(-1), 2).to(q.dtype)
    g = torch.sign(q) * (excess.clamp(min=0.0) / outside[..., None] + inside * nearest)  # (2, B, Q, K, T, 2)
    gx = c * g[..., 0] - s * g[..., 1]  # (2, B, Q, K, T): d/d(probe x), sub-map frame
    gy = s * g[..., 0] + c * g[..., 1]
    gth = gx * d_pts[..., 0:1] + gy * d_pts[..., 1:2]
    dd = torch.stack([(w * gx).sum(-2), (w * gy).sum(-2), (w * gth).sum(-2)], -2)  # (2, B, Q, 3, T)
    u = w2 - w2 * d / resolution
    dj = torch.where(present, -w1 * w2 / resolution / (1.0 + u * u), torch.zeros_like(u))  # (2, B, Q, T)
    dlogit = torch.where(j > ABSENT_J, dj * (1.0 / j + 1.0 / (1.0 - j)), torch.zeros_like(dj))
    tan = torch.stack([dj.unsqueeze(-2) * dd, dlogit.unsqueeze(-2) * dd], -1)  # (2, B, Q, 3, T, 2)
    return val, tan[0] - tan[1]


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
