"""The encoders the three variants share: the sub-map's CNN with spatial self-attention,
the footprint image's CNN, and the training-only occupancy decoder."""

from dataclasses import dataclass
from typing import Tuple

import numpy as np
import torch
import torch.nn as nn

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
        # oneDNN's convolutions run faster on channels-last input (README, latency); the
        # values are the same up to float rounding.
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
