"""Checkpoints: weights plus the model config, the dataset manifest summary, metrics, the
training history (one entry per run that wrote the weights: its config, dataset and step
range; kept when the training state is stripped) and (optionally) the training state for
resuming. Loading validates variant and shapes."""

import dataclasses
import hashlib
import os
from pathlib import Path

import torch

from npfield_ros1.config import ConfigError, from_dict
from npfield_ros1.models import VARIANTS, build_model
from npfield_ros1.models.errors import ModelError

CKPT_VERSION = 1


def dataset_summary(ds) -> dict:
    """What a checkpoint records about the data it was trained on."""
    raw = (Path(ds.root) / "manifest.json").read_bytes()
    m = ds.manifest
    return {
        "path": str(ds.root), "manifest_sha256": hashlib.sha256(raw).hexdigest(), "seed": m["seed"],
        "counts": m["counts"], "splits": {k: len(v) for k, v in m["splits"].items()},
        "stress": len(m.get("stress_ids", [])), "footprints": m["footprints"],
        "obstacle": m["config"]["obstacle"],  # the walker model the dynamic variants learned
    }


def save_checkpoint(path, model, extra: dict) -> None:
    """Write atomically (temporary file + rename) so a crash never leaves a truncated file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    core = model.module if hasattr(model, "module") else model
    blob = {
        "version": CKPT_VERSION,
        "variant": core.variant,
        "config": dataclasses.asdict(core.cfg),
        "state_dict": {k: v.detach().cpu() for k, v in core.state_dict().items()},
    }
    blob.update(extra)
    tmp = path.parent / (".%s.partial-%d" % (path.name, os.getpid()))
    try:
        torch.save(blob, tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def read_checkpoint(path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise ModelError("%s: checkpoint not found" % path)
    try:
        blob = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as exc:  # torch raises several types for truncated/corrupt zip archives
        raise ModelError("%s: not a readable checkpoint (truncated or corrupt: %s)" % (path, exc)) from None
    if not isinstance(blob, dict) or blob.get("version") != CKPT_VERSION or "state_dict" not in blob:
        raise ModelError("%s: not an npfield_ros1 checkpoint (version %r)" % (path, blob.get("version") if isinstance(blob, dict) else None))
    return blob


def legacy_config(v: str, conf: dict) -> dict:
    """A checkpoint's model config with the switches of features added after it was written
    set to the architecture it was trained as."""
    enc = conf.get("encoder", {})
    if "sdf_input" not in enc:
        # Written before the distance channel and footprint probes existed: one probe at the
        # pose and no distance input is exactly that architecture.
        conf = dict(conf, encoder=dict(enc, sdf_input=False, probe_x=[0.0], probe_y=[0.0]))
    if v in ("dynamic_mlp", "gpt") and "speed_input" not in conf:
        conf = dict(conf, speed_input=False)  # written before speeds: every walker at 0.3 m/s
    if v in ("dynamic_mlp", "gpt") and "speed_potentials" not in conf:
        conf = dict(conf, speed_potentials=False)  # written before the walker's potential offsets
    return conf


def history(blob: dict) -> list:
    """The training history of a checkpoint; for one written before histories were kept,
    one entry rebuilt from its train_config and last validation step."""
    if "history" in blob:
        return list(blob["history"])
    tc, val = blob.get("train_config"), blob.get("metrics", {}).get("validation", {})
    if tc is None:
        return []
    return [{"train_config": tc, "steps": [None, val.get("step")], "variant_config": blob.get("config"),
             "dataset_sha256": blob.get("dataset", {}).get("manifest_sha256"),
             "note": "written before histories were kept: earlier resumes are not recorded here "
                     "(config/train.yaml says how the shipped weights were obtained)"}]


def load_model(path, variant: str = None, device: str = "cpu"):
    """Rebuild the model stored in ``path``; ``variant`` if given must match."""
    blob = read_checkpoint(path)
    v = blob.get("variant")
    if v not in VARIANTS:
        raise ModelError("%s: unknown variant %r in checkpoint" % (path, v))
    if variant is not None and v != variant:
        raise ModelError("%s: checkpoint is variant %r, expected %r" % (path, v, variant))
    conf = legacy_config(v, blob["config"])
    try:
        cfg = from_dict(VARIANTS[v][1], conf, "%s:config" % path)
    except ConfigError as exc:
        raise ModelError(str(exc)) from None
    model = build_model(v, cfg)
    try:
        model.load_state_dict(blob["state_dict"], strict=True)
    except RuntimeError as exc:
        raise ModelError("%s: weights do not fit the %s architecture: %s" % (path, v, str(exc).splitlines()[0])) from None
    return model.to(device).eval(), blob
