"""Training loop: Adam(W), warm-up + cosine LR, gradient clipping, periodic validation,
checkpoint and resume, optional bf16 autocast on CUDA, DistributedDataParallel under torchrun."""

import math
import os
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import List

import torch
import torch.distributed as dist
import torch.nn.functional as F

from npfield_ros1.config import ConfigError, from_dict, read_yaml
from npfield_ros1.dataset import PotentialDataset
from npfield_ros1.models import VARIANTS, build_model
from npfield_ros1.models.checkpoint import dataset_summary, legacy_config, read_checkpoint, save_checkpoint
from npfield_ros1.models.checkpoint import history as history_of
from npfield_ros1.models.data import BatchSampler
from npfield_ros1.models.errors import ModelError
from npfield_ros1.models.features import WalkerBox


@dataclass
class TrainConfig:
    steps: int = 3000  # fits a CPU session; more only helps (the shipped weights: config/train.yaml)
    batch_frames: int = 32  # frames per step (map encoder runs once per frame)
    queries_per_frame: int = 256  # queries sharing a frame's encoding
    lr: float = 2e-3  # AdamW peak learning rate
    weight_decay: float = 1e-4
    warmup: int = 100  # linear warm-up steps, then cosine decay to 5 %
    grad_clip: float = 1.0  # global norm
    lambda_map: float = 1.0  # weight of the auxiliary occupancy loss
    alpha: float = 2.0  # extra weight near the dynamic obstacle
    sigma: float = 0.5  # m, width of that weighting
    near_dynamic: float = 0.0  # share of a frame's queries drawn near the obstacle's track (0: uniform)
    val_every: int = 250  # steps between validation + checkpoint
    val_frames: int = 64  # frames in the fixed validation batch
    seed: int = 0
    amp: bool = False  # bf16 autocast on CUDA only
    threads: int = 2  # intra-op CPU threads per process
    # A checkpoint to start from (fine-tuning): its weights, a fresh optimizer and schedule;
    # parameters it lacks (a newer input's) keep their initialisation. "" = from scratch.
    init: str = ""
    freeze: List[str] = field(default_factory=list)  # parameter-name prefixes kept fixed (e.g. map_enc)
    # Parameter-name prefixes trained at ``boost`` x lr: zero-initialised new inputs, which
    # Adam moves about lr per step, would otherwise need thousands of steps to reach O(1).
    boosted: List[str] = field(default_factory=list)
    boost: float = 10.0

    def __post_init__(self):
        if min(self.steps, self.batch_frames, self.queries_per_frame, self.val_every, self.val_frames, self.threads) < 1:
            raise ConfigError("train: steps, batch sizes, val_every, val_frames and threads must be >= 1")
        if not self.lr > 0:
            raise ConfigError("train.lr must be positive")
        if not 0.0 <= self.near_dynamic <= 1.0:
            raise ConfigError("train.near_dynamic must lie in [0, 1]")
        if not self.boost > 0:
            raise ConfigError("train.boost must be positive")


def load_train_config(path, variant: str, stage: str = None):
    """(TrainConfig, model-config overrides) for ``variant`` from the training YAML; a
    ``stage`` (a key of the variant's ``stages``) overrides the variant's section in turn."""
    data = read_yaml(path)
    merged = dict(data.get("common", {}))
    section = dict(data.get(variant, {}) or {})
    stages = section.pop("stages", {}) or {}
    model_over = section.pop("model", {}) or {}
    merged.update(section)
    if stage is not None:
        if stage not in stages:
            raise ConfigError("%s: %s has no stage %r (known: %s)" % (path, variant, stage, ", ".join(stages) or "none"))
        over = dict(stages[stage])
        model_over = dict(model_over, **(over.pop("model", {}) or {}))
        merged.update(over)
    where = "%s:%s%s" % (path, variant, "" if stage is None else ".stages." + stage)
    return from_dict(TrainConfig, merged, where), model_over


def map_loss(logits: torch.Tensor, grid: torch.Tensor) -> torch.Tensor:
    """Cross-entropy of the occupancy reconstruction (unknown counts as occupied)."""
    target = ((grid.to(torch.int16) >= 50) | (grid.to(torch.int16) < 0)).float()
    return F.binary_cross_entropy_with_logits(logits, target)


def potential_loss(pred: torch.Tensor, target: torch.Tensor, dist: torch.Tensor, alpha: float, sigma: float):
    """Weighted MSE: mean of (1 + alpha exp(-(d/sigma)^2 / 2)) (yhat - y)^2; all (B, H)."""
    w = 1.0 + alpha * torch.exp(-0.5 * (dist / sigma) ** 2)
    return (w * (pred - target) ** 2).mean()


def _lr(step, cfg: TrainConfig):
    if step < cfg.warmup:
        return cfg.lr * (step + 1) / cfg.warmup
    p = (step - cfg.warmup) / max(1, cfg.steps - cfg.warmup)
    return cfg.lr * (0.05 + 0.95 * 0.5 * (1 + math.cos(math.pi * min(1.0, p))))


def _to(batch, device):
    return {k: v.to(device, non_blocking=True) for k, v in batch.items()}


def _loss(model, batch, cfg: TrainConfig, amp: bool):
    with torch.autocast("cuda", dtype=torch.bfloat16, enabled=amp):
        pred, logits = model(batch["grid"], batch["fp"], batch["poses"], batch["obstacle"])
    pred, logits = pred.float(), logits.float()
    l_pot = potential_loss(pred, batch["target"], batch["dist"], cfg.alpha, cfg.sigma)
    l_map = map_loss(logits, batch["grid"])
    return l_pot + cfg.lambda_map * l_map, l_pot, l_map, pred


def train(variant: str, data_dir, out, cfg: TrainConfig, model_overrides=None, device: str = "cpu",
          resume: bool = True, progress: bool = True, log=print) -> dict:
    """Train ``variant`` on ``data_dir`` and write the checkpoint ``out``; returns final metrics."""
    from tqdm import tqdm

    if variant not in VARIANTS:
        raise ModelError("unknown variant %r (known: %s)" % (variant, ", ".join(VARIANTS)))
    world = int(os.environ.get("WORLD_SIZE", "1"))
    rank = int(os.environ.get("RANK", "0"))
    if world > 1 and not dist.is_initialized():
        dist.init_process_group("nccl" if device.startswith("cuda") else "gloo")
    if device.startswith("cuda"):
        if not torch.cuda.is_available():
            raise ModelError("device %r requested but CUDA is not available" % device)
        device = "cuda:%d" % int(os.environ.get("LOCAL_RANK", "0"))
    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    ds = PotentialDataset(data_dir)
    cfg_cls = VARIANTS[variant][1]
    mcfg = from_dict(cfg_cls, model_overrides or {}, "model")
    mcfg.encoder.submap_size, mcfg.encoder.resolution = ds.size, ds.resolution
    mcfg.horizon = ds.config["obstacle"]["horizon"]
    if hasattr(mcfg, "dt"):
        mcfg.dt = float(ds.config["obstacle"]["dt"])
    if hasattr(mcfg, "walker"):  # the walker box and J(s) the dataset's labels were made with
        ob, pot = ds.config["obstacle"], ds.config["potential"]
        mcfg.walker = WalkerBox((0.5 * float(ob["length"]), 0.5 * float(ob["width"])), (float(pot["w1"]), float(pot["w2"])),
                                mcfg.walker.soft_min)
    model = build_model(variant, mcfg).to(device)
    step0, history, runs = 0, [], []
    out = Path(out)
    resuming = resume and out.exists()
    if cfg.init and not resuming:
        runs = _init_from(model, cfg.init, variant, log)
    for name, p in model.named_parameters():
        if any(name.startswith(f) for f in cfg.freeze):
            p.requires_grad_(False)
    normal, fast = [], []
    for name, p in model.named_parameters():
        if p.requires_grad:
            (fast if any(name.startswith(b) for b in cfg.boosted) else normal).append(p)
    groups = [{"params": normal, "scale": 1.0}]
    if fast:  # a group of its own (the same on resume: the prefixes are in the config)
        groups.append({"params": fast, "scale": cfg.boost})
    opt = torch.optim.AdamW(groups, lr=cfg.lr, weight_decay=cfg.weight_decay)
    if resuming:
        blob = read_checkpoint(out)
        if blob.get("variant") != variant or "train_state" not in blob:
            raise ModelError("%s: exists but is not a resumable %s checkpoint (remove it or pass --no-resume)" % (out, variant))
        model.load_state_dict(blob["state_dict"])
        opt.load_state_dict(blob["train_state"]["optimizer"])
        step0, history = blob["train_state"]["step"], blob["train_state"]["history"]
        runs = history_of(blob)
        log("resuming %s from step %d" % (out, step0))
    summary = dataset_summary(ds)
    run = {"train_config": asdict(cfg), "steps": [step0, step0], "dataset_sha256": summary["manifest_sha256"],
           "variant_config": asdict(mcfg), "init": cfg.init or None, "resumed": bool(resuming)}
    core = model
    if world > 1:
        model = torch.nn.parallel.DistributedDataParallel(model)
    dynamic = core.dynamic
    sampler = BatchSampler(ds, "train", dynamic, seed=cfg.seed * 1000 + rank + 7919 * step0,
                           near_dynamic=cfg.near_dynamic)
    val_batch = _to(BatchSampler(ds, "val", dynamic, seed=12345).sample(cfg.val_frames, cfg.queries_per_frame), device)
    amp = cfg.amp and device.startswith("cuda")
    bar = tqdm(range(step0, cfg.steps), initial=step0, total=cfg.steps, desc="train %s" % variant,
               disable=not progress or rank != 0)
    t0 = time.perf_counter()
    metrics = {}
    for step in bar:
        for g in opt.param_groups:
            g["lr"] = _lr(step, cfg) * g.get("scale", 1.0)  # optimizer states saved before boosts have none
        model.train()
        batch = _to(sampler.sample(cfg.batch_frames, cfg.queries_per_frame), device)
        loss, l_pot, l_map, _ = _loss(model, batch, cfg, amp)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), cfg.grad_clip)
        opt.step()
        if rank == 0:
            bar.set_postfix(pot="%.5f" % l_pot.item(), map="%.3f" % l_map.item())
        last = step + 1 == cfg.steps
        if (step + 1) % cfg.val_every == 0 or last:
            model.eval()
            with torch.no_grad():
                _, v_pot, v_map, pred = _loss(model, val_batch, cfg, amp)
                mae = (pred - val_batch["target"]).abs().mean().item()
            metrics = {"step": step + 1, "val_loss_pot": v_pot.item(), "val_loss_map": v_map.item(), "val_mae": mae,
                       "train_loss_pot": l_pot.item(), "seconds": round(time.perf_counter() - t0, 1)}
            history.append(metrics)
            run["steps"][1] = step + 1
            if rank == 0:
                log("step %d: val_mae %.4f val_pot %.5f val_map %.4f" % (step + 1, mae, v_pot.item(), v_map.item()))
                save_checkpoint(out, core, {
                    "dataset": summary, "train_config": asdict(cfg), "metrics": {"validation": metrics},
                    "history": runs + [run],
                    "train_state": {"optimizer": opt.state_dict(), "step": step + 1, "history": history},
                })
    if world > 1:
        dist.barrier()
        dist.destroy_process_group()
    return metrics


def _init_from(model, path, variant: str, log) -> list:
    """Load the weights of checkpoint ``path`` into ``model`` (same variant); parameters the
    checkpoint lacks must be ones the model's newer inputs added (their zero initialisation
    keeps the old behaviour). Returns the checkpoint's training history."""
    blob = read_checkpoint(path)
    if blob.get("variant") != variant:
        raise ModelError("%s: init checkpoint is variant %r, expected %r" % (path, blob.get("variant"), variant))
    old = legacy_config(variant, blob["config"])
    if old.get("encoder", {}).get("sdf_input") is False and model.cfg.encoder.sdf_input:
        raise ModelError("%s: init checkpoint has no distance channel; train from scratch" % path)
    try:
        missing, unexpected = model.load_state_dict(blob["state_dict"], strict=False)
    except RuntimeError as exc:  # shapes differ: another width or encoder
        raise ModelError("%s: weights do not fit the %s architecture: %s" % (path, variant, str(exc).splitlines()[-1].strip())) from None
    new_inputs = ("speed_w", "heads.w_speed", "heads.w_pot", "heads.out_pot", "fusion_speed.", "query_pot.", "out_pot")
    bad = [k for k in missing if not k.startswith(new_inputs)] + list(unexpected)
    if bad:
        raise ModelError("%s: weights do not fit the %s architecture (%s)" % (path, variant, ", ".join(bad[:4])))
    log("initialised from %s (new, their contribution starting at zero: %s)" % (path, ", ".join(missing) or "none"))
    return history_of(blob)


def strip_train_state(path) -> None:
    """Drop the optimizer state from a finished checkpoint (what ships under models/)."""
    blob = read_checkpoint(path)
    blob.pop("train_state", None)
    tmp = Path(path).parent / (".%s.strip" % Path(path).name)
    torch.save(blob, tmp)
    os.replace(tmp, path)
