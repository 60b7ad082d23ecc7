"""Parts shared by the three variants: map and footprint encoders, occupancy decoder,
query features, the weighted potential loss.

Coordinates: poses and obstacle states are in the sub-map frame (``_local``): x, y in
metres from the window's lower-left corner, 0..S*res; headings in radians.
"""

import math
from dataclasses import dataclass

import torch
import torch.nn as nn
import torch.nn.functional as F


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


# Obstacle state the dynamic variants get when a scene has no moving obstacle: far outside
# the window, where it influences nothing. Trained on the dataset's static frames.
NO_OBSTACLE = (-5.0, -5.0, 0.0)


def grid_channels(grid: torch.Tensor) -> torch.Tensor:
    """(B, S, S) int8 occupancy values -> (B, 2, S, S) float: occupied, unknown."""
    g = grid.to(torch.int16)
    return torch.stack([(g >= 50).float(), (g < 0).float()], dim=1)


class MapEncoder(nn.Module):
    """CNN over the sub-map, then spatial self-attention over its 13 x 13 feature map.

    Returns the attended feature map (B, C, 13, 13) (sampled at query positions by the
    heads) and a global embedding (B, map_embed).
    """

    def __init__(self, cfg: EncoderConfig):
        super().__init__()
        c = cfg.channels
        self.cnn = nn.Sequential(
            nn.Conv2d(2, c // 2, 3, padding=1), nn.GELU(),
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
        f = self.cnn(grid_channels(grid))  # (B, C, s, s)
        b, c, s, _ = f.shape
        t = f.flatten(2).transpose(1, 2) + self.pos  # (B, s*s, C)
        h = self.ln1(t)
        t = t + self.attn(h, h, h, need_weights=False)[0]
        t = t + self.mlp(self.ln2(t))
        fmap = t.transpose(1, 2).reshape(b, c, s, s)  # (B, C, s, s)
        return fmap, self.proj(t.mean(dim=1))  # (B, C, s, s), (B, E)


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


def pose_features(poses: torch.Tensor, window_m: float, octaves: int) -> torch.Tensor:
    """(..., 3) poses -> (..., 4 + 4*octaves): x, y scaled to [-1, 1], sin, cos, Fourier(x, y)."""
    xy = poses[..., :2] * (2.0 / window_m) - 1.0
    th = poses[..., 2:3]
    feats = [xy, torch.sin(th), torch.cos(th)]
    for k in range(octaves):
        a = xy * (math.pi * 2 ** k)
        feats += [torch.sin(a), torch.cos(a)]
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

    def forward(self, grid, fp_img, poses, obstacle=None):
        """Training pass (what DistributedDataParallel wraps): potentials and occupancy logits."""
        enc = self.encode(grid, fp_img)
        pred = self.query(enc, poses, obstacle)
        return pred, self.aux_logits(enc)

    def encode(self, grid, fp_img):
        """grid (B, S, S) int8, fp_img (B, S, S) -> per-frame encoding: feature map, embeddings."""
        fmap, g = self.map_enc(grid)
        return {"fmap": fmap, "g": g, "fp": self.fp_enc(fp_img)}

    def aux_logits(self, enc):
        return self.decoder(enc["g"])  # (B, S, S)
