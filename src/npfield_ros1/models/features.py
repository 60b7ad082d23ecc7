"""Query features: pose features (scaled coordinates, Fourier features), the obstacle's
state features, and the map features sampled at the footprint probes.

Coordinates: poses and obstacle states are in the sub-map frame (``_local``): x, y in
metres from the window's lower-left corner, 0..S*res; headings in radians; an obstacle
state is (x, y, heading[, speed m/s]).
"""

import math
from dataclasses import dataclass
from typing import Tuple

import torch
import torch.nn.functional as F


# Obstacle state the dynamic variants get when a scene has no moving obstacle: far outside
# the window, where it influences nothing. Trained on the dataset's static frames.
# Its speed is the reference speed, where the speed inputs are zero: the old behaviour.
NO_OBSTACLE = (-5.0, -5.0, 0.0, 0.3)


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


def obstacle_speed(obs: torch.Tensor, default: float) -> torch.Tensor:
    """(..., 3|4) obstacle states -> (..., 1) speed [m/s]: the fourth column, or ``default``
    for states given without one (the speed every walker had before speeds were sampled)."""
    if obs.shape[-1] >= 4:
        return obs[..., 3:4]
    return torch.full_like(obs[..., :1], default)


def speed_offsets(poses: torch.Tensor, obstacle: torch.Tensor, times, v_ref: float):
    """How much farther the query is from where the obstacle really is at each time than
    from where it would be at the reference speed: r(v t) - r(v_ref t), (B, Q, T) [m].

    poses (B, Q, 3); obstacle (B, 3|4) at t = 0; ``times`` (T,) [s]. Zero at v = v_ref
    for every weight, so a model that learns speed from these keeps its reference-speed
    behaviour exactly; also returns what the forward-mode Jacobian needs: the offsets of
    the query from both predicted centres (B, Q, T, 2) and both distances (B, Q, T).
    """
    t = torch.as_tensor(times, dtype=poses.dtype, device=poses.device)  # (T,)
    v = obstacle_speed(obstacle, v_ref)[:, None, :]  # (B, 1, 1)
    th = obstacle[:, None, 2:3]
    direction = torch.cat([torch.cos(th), torch.sin(th)], -1)[:, :, None, :]  # (B, 1, 1, 2)
    rel = poses[..., None, :2] - obstacle[:, None, None, :2]  # (B, Q, 1, 2)
    d_v = rel - (v * t)[..., None] * direction  # (B, Q, T, 2)
    d_ref = rel - (v_ref * t)[None, None, :, None] * direction
    r_v = torch.sqrt((d_v ** 2).sum(-1) + 1e-6)
    r_ref = torch.sqrt((d_ref ** 2).sum(-1) + 1e-6)
    return r_v - r_ref, (d_v, r_v, d_ref, r_ref)


ABSENT_J = 1e-3  # the J whose logit stands for a walker out of the window (a finite feature)


@dataclass
class WalkerBox:
    """The walker as the dataset labels it, for :func:`speed_potentials`."""
    half: Tuple[float, float] = (0.35, 0.25)  # m, half length (along its heading) and width: the dataset's 0.7 x 0.5 m box
    w: Tuple[float, float] = (1.0 / math.pi, 0.5)  # w1, w2 of the dataset's J(s)
    soft_min: float = 0.05  # m, temperature of the soft minimum over the probes: smooth, within a few cm of the minimum

    def __post_init__(self):
        if len(self.half) != 2 or min(self.half) <= 0 or len(self.w) != 2 or self.soft_min <= 0:
            raise ValueError("walker: half needs two positive half-sizes, w two weights, soft_min must be positive")


def walker_distances(points: torch.Tensor, obstacle: torch.Tensor, times, speed: torch.Tensor, half_size,
                     window_m: float):
    """Signed distance from each footprint probe to the walker's box at each time, as the
    dataset rasterises it: a ``2 * half_size`` rectangle along its heading, the part of it
    inside the window only. (..., B, Q, K, T) [m], whether any of the walker is in the
    window (..., B, 1, 1, T), and what the forward-mode Jacobian needs (the probes' offsets
    in the walker's frame (..., B, Q, K, T, 2), their excess over the half-size, the
    outside distance).

    The part in the window is the box cut along its heading where its centre line leaves
    the window: a walker leaves it front or back first, and a fast one leaves it within
    the horizon (the error this cut removes is most of a speed-blind model's error there).
    points (B, Q, K, 2) sub-map frame; obstacle (B, 3|4) at t = 0; speed (..., B, 1, 1, 1) m/s;
    ``times`` (T,) [s], or (Q, 1, 1) for one time per query (T = 1: an MPC stage's pose k at step k).
    """
    t = torch.as_tensor(times, dtype=points.dtype, device=points.device)  # (T,)
    th = obstacle[:, 2]
    c, s = torch.cos(th)[:, None, None, None], torch.sin(th)[:, None, None, None]  # (B, 1, 1, 1)
    travel = speed * t  # (..., B, 1, 1, T) along the heading
    # Liang-Barsky: the interval of the centre line (offsets from the centre along the
    # heading) whose points lie in the window, cut to the box's own length.
    lo, hi = torch.full_like(travel, -half_size[0]), torch.full_like(travel, half_size[0])
    for centre0, u in ((obstacle[:, 0], c), (obstacle[:, 1], s)):
        centre = centre0[:, None, None, None] + travel * u
        u = torch.where(u.abs() < 1e-6, torch.full_like(u, 1e-6), u)
        a, b = -centre / u, (window_m - centre) / u
        lo, hi = torch.maximum(lo, torch.minimum(a, b)), torch.minimum(hi, torch.maximum(a, b))
    present = hi > lo
    rel = points[..., None, :] - obstacle[:, None, None, None, :2]  # (B, Q, K, 1, 2)
    along = c * rel[..., 0] + s * rel[..., 1] - travel - 0.5 * (lo + hi)  # (..., B, Q, K, T): from the cut box's centre
    across = (-s * rel[..., 0] + c * rel[..., 1]).expand_as(along)
    q = torch.stack([along, across], -1)  # (..., B, Q, K, T, 2)
    half = torch.stack([(0.5 * (hi - lo)).clamp(min=0.0).expand_as(along), torch.full_like(along, half_size[1])], -1)
    excess = q.abs() - half
    outside = torch.sqrt(excess.clamp(min=0.0).square().sum(-1) + 1e-8)
    return outside + excess.max(-1).values.clamp(max=0.0), present, (q, excess, outside)


def footprint_walker_distance(dist: torch.Tensor, tau: float):
    """Soft minimum over the probes (..., K, T) -> (..., T) and its weights (..., K, T):
    the footprint's distance to the walker, smooth so that its Jacobian is continuous."""
    return -tau * torch.logsumexp(-dist / tau, dim=-2), torch.softmax(-dist / tau, dim=-2)


def walker_potential(dist: torch.Tensor, resolution: float, w1: float, w2: float):
    """The reference potential of a footprint ``dist`` metres from the walker, J(s) =
    w1 (pi/2 + arctan(w2 - w2 s)) with s in cells (:func:`npfield_ros1.potential.cell_potential`)."""
    return w1 * (0.5 * math.pi + torch.atan(w2 - w2 * dist / resolution))


def speed_potentials(poses: torch.Tensor, obstacle: torch.Tensor, probe_mat: torch.Tensor, times, v_ref: float,
                     walker: WalkerBox, resolution: float, window_m: float):
    """What the walker alone would add to the potential where it really is at each time,
    against where it would be at the reference speed: (B, Q, T, 2), the differences of
    J and of logit(J) (:func:`walker_potential` of the footprint's soft distance to the
    walker's box in the window; J = 0 once it has left, logit(J) then that of J = 0.001).
    Zero at v = v_ref whatever the weights, like :func:`speed_offsets`;
    unlike the distance offset it has the potential's own shape, so a model reads a walker
    metres from where the reference speed puts it without learning that shape again.
    Also returns the parts the forward-mode Jacobian needs, both speeds stacked first.
    """
    pts = probe_points(poses, probe_mat)  # (B, Q, K, 2)
    v = obstacle_speed(obstacle, v_ref)[:, :, None, None]  # (B, 1, 1, 1)
    speeds = torch.stack([v, torch.full_like(v, v_ref)])  # (2, B, 1, 1, 1): both speeds in one pass
    raw, present, aux = walker_distances(pts, obstacle, times, speeds, walker.half, window_m)  # (2, B, Q, K, T)
    d, w = footprint_walker_distance(raw, walker.soft_min)  # (2, B, Q, T)
    present = present[..., 0, :]  # (2, B, 1, T)
    j = torch.where(present, walker_potential(d, resolution, *walker.w), torch.zeros_like(d))
    jl = j.clamp(min=ABSENT_J)
    val = torch.stack([j, torch.log(jl) - torch.log1p(-jl)], -1)  # (2, B, Q, T, 2)
    return val[0] - val[1], (aux, d, w, j, present)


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
