"""Neural potential models (PyTorch): NPField-StaticMLP, NPField-DynamicMLP, NPField-GPT,
their checkpoints, training, evaluation and the inference API used by the MPC.

Files: ``encoders`` (map and footprint CNNs, occupancy decoder), ``features`` (pose,
obstacle and speed features, footprint probes), ``jacobians`` (the hand-written exact
Jacobians), ``base`` (what the variants share), one file per variant, ``checkpoint``,
``data`` and ``train`` (training batches, the loss and loop), ``evaluate``, ``inference``.
The inference API never imports the dataset generator (the obstacle rasteriser it shares
with it lives in :mod:`npfield_ros1.geometry.raster`).
"""

from npfield_ros1.models.dynamic_mlp import DynamicMLP, DynamicMLPConfig
from npfield_ros1.models.errors import ModelError
from npfield_ros1.models.gpt import GPT, GPTConfig
from npfield_ros1.models.static_mlp import StaticMLP, StaticMLPConfig

VARIANTS = {
    "static_mlp": (StaticMLP, StaticMLPConfig),
    "dynamic_mlp": (DynamicMLP, DynamicMLPConfig),
    "gpt": (GPT, GPTConfig),
}


def build_model(variant: str, cfg=None):
    """Instantiate a variant by name with its config (default config when None)."""
    if variant not in VARIANTS:
        raise ModelError("unknown model variant %r (known: %s)" % (variant, ", ".join(VARIANTS)))
    cls, cfg_cls = VARIANTS[variant]
    return cls(cfg if cfg is not None else cfg_cls())


__all__ = ["VARIANTS", "build_model", "ModelError", "StaticMLP", "DynamicMLP", "GPT",
           "StaticMLPConfig", "DynamicMLPConfig", "GPTConfig"]
