"""The reference-potential dataset: sub-map sampling, exact labels, sharded storage.

``generate`` writes a directory of memory-mappable ``.npy`` shards plus ``manifest.json``
(written last, and the whole directory renamed into place, so an interrupted run never
looks complete). :class:`PotentialDataset` reads it back for training and evaluation.
"""

from npfield_ros1.dataset.config import DatasetConfig, MapSourceConfig, ObstacleConfig, OrientationConfig
from npfield_ros1.dataset.errors import DatasetError
from npfield_ros1.dataset.generate import generate
from npfield_ros1.dataset.store import PotentialDataset

__all__ = [
    "DatasetConfig",
    "MapSourceConfig",
    "ObstacleConfig",
    "OrientationConfig",
    "DatasetError",
    "generate",
    "PotentialDataset",
]
