"""Configuration of the dataset generator (one dataclass per part, validated on load)."""

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import List, Optional

import numpy as np

from npfield_ros1.config import ConfigError, from_dict, read_yaml
from npfield_ros1.geometry.raster import ObstacleConfig  # noqa: F401 (the recipe's obstacle section)
from npfield_ros1.potential import PotentialConfig


@dataclass
class SpeedConfig:
    """The walker's speed, drawn per obstacle variant (each heading of a sub-map): point
    masses at ``values`` with probabilities ``weights``, the remaining probability uniform
    over ``uniform`` [m/s]. The point masses make the per-speed test numbers exact speeds;
    the uniform part teaches the speeds between them (a tracker's estimate is continuous)."""

    values: List[float] = field(default_factory=lambda: [0.3])  # m/s
    weights: List[float] = field(default_factory=lambda: [1.0])  # probability of each value
    uniform: List[float] = field(default_factory=lambda: [0.0, 1.5])  # m/s range of the rest

    def __post_init__(self):
        if len(self.values) != len(self.weights):
            raise ConfigError("obstacle_speeds.values and weights need the same length")
        if any(v < 0 or not math.isfinite(v) for v in self.values) or any(w < 0 for w in self.weights):
            raise ConfigError("obstacle_speeds: values and weights must be finite and non-negative")
        if sum(self.weights) > 1.0 + 1e-9:
            raise ConfigError("obstacle_speeds.weights must sum to at most 1 (the rest is uniform)")
        if len(self.uniform) != 2 or not 0 <= self.uniform[0] <= self.uniform[1] or not math.isfinite(self.uniform[1]):
            raise ConfigError("obstacle_speeds.uniform must be [low, high] with 0 <= low <= high")

    def sample(self, rng, n: int):
        """``n`` speeds [m/s] from the distribution (one ``rng.random`` and one
        ``rng.uniform`` call per speed, so the draw count does not depend on the outcome)."""
        u = rng.random(n)
        cont = rng.uniform(self.uniform[0], self.uniform[1], n)
        edges = np.cumsum(self.weights)
        idx = np.searchsorted(edges, u, side="right")  # == len(values): the uniform part
        vals = np.asarray(list(self.values) + [0.0])
        return np.where(idx < len(self.values), vals[np.minimum(idx, len(self.values))], cont)


@dataclass
class OrientationConfig:
    """How query headings are sampled at each cell centre."""

    per_cell: int = 10  # as in the paper
    bins: int = 36  # headings come from this many bins, rotated by a random offset per sub-map

    def __post_init__(self):
        if not 1 <= self.per_cell <= self.bins:
            raise ConfigError("orientations.per_cell must lie in [1, orientations.bins]")


@dataclass
class SplitConfig:
    """Fractions of sub-maps per split (disjoint by sub-map)."""

    train: float = 0.7
    val: float = 0.15
    test: float = 0.15

    def __post_init__(self):
        if min(self.train, self.val, self.test) < 0 or abs(self.train + self.val + self.test - 1.0) > 1e-6:
            raise ConfigError("splits must be non-negative and sum to 1")


@dataclass
class MapSourceConfig:
    """One source of sub-maps: a generator (``city``, ``office``) or a map ``file``."""

    kind: str = "city"  # city | office | file
    count: int = 4  # generated maps (generators only)
    size_m: float = 25.6  # side of a generated map [m]
    path: str = ""  # file: MovingAI .map, map_server .yaml or an image (needs resolution)
    resolution: Optional[float] = None  # m/pixel of a bare image
    weight: float = 1.0  # relative sampling weight of this source
    optional: bool = False  # skip with a warning when the file is missing (e.g. ../shared)

    def __post_init__(self):
        if self.kind not in ("city", "office", "file"):
            raise ConfigError("sources[].kind must be city, office or file, got %r" % self.kind)
        if self.kind == "file" and not self.path:
            raise ConfigError("sources[].path is required for kind 'file'")
        if self.weight <= 0 or self.count < 1 or self.size_m <= 0:
            raise ConfigError("sources[].weight, count and size_m must be positive")


@dataclass
class DatasetConfig:
    """The whole dataset recipe."""

    seed: int = 0  # everything is a deterministic function of it
    num_submaps: int = 1000  # paper scale
    submap_size: int = 50  # cells per side (5 m at 0.1 m): the network's input window
    resolution: float = 0.1  # m/cell
    footprints_file: str = "footprints.yaml"
    footprints: List[str] = field(default_factory=lambda: ["husky_folded", "husky_arm"])
    potential: PotentialConfig = field(default_factory=PotentialConfig)
    obstacle: ObstacleConfig = field(default_factory=ObstacleConfig)
    # Without this section every walker moves at obstacle.speed (the paper's recipe).
    obstacle_speeds: Optional[SpeedConfig] = None
    orientations: OrientationConfig = field(default_factory=OrientationConfig)
    splits: SplitConfig = field(default_factory=SplitConfig)
    stress_submaps: int = 50  # test sub-maps that also get the direction-reversal labels
    shard_submaps: int = 100  # sub-maps per shard file (about 310 MB of labels)
    workers: int = 0  # 0 = os.cpu_count()
    sources: List[MapSourceConfig] = field(default_factory=lambda: [MapSourceConfig("city"), MapSourceConfig("office")])
    base_dir: str = "."  # directory relative paths are resolved against (the YAML's own)

    def __post_init__(self):
        if self.num_submaps < 1:
            raise ConfigError("num_submaps must be >= 1")
        if self.submap_size < 8:
            raise ConfigError("submap_size must be >= 8 cells")
        if not self.resolution > 0:
            raise ConfigError("resolution must be positive")
        if not self.footprints:
            raise ConfigError("footprints must name at least one footprint")
        if not self.sources:
            raise ConfigError("sources must list at least one map source")
        if self.shard_submaps < 1 or self.stress_submaps < 0 or self.workers < 0:
            raise ConfigError("shard_submaps >= 1, stress_submaps >= 0, workers >= 0")

    @property
    def num_variants(self) -> int:
        """1 static frame + headings x horizon dynamic frames."""
        return 1 + self.obstacle.headings * self.obstacle.horizon

    def resolve(self, p: str) -> Path:
        path = Path(p)
        return path if path.is_absolute() else Path(self.base_dir) / path

    def n_workers(self) -> int:
        return self.workers or os.cpu_count() or 1

    @classmethod
    def from_yaml(cls, path, **overrides) -> "DatasetConfig":
        data = read_yaml(path)
        data.setdefault("base_dir", str(Path(path).resolve().parent))
        data.update({k: v for k, v in overrides.items() if v is not None})
        return from_dict(cls, data, str(path))
