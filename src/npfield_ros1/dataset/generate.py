"""Dataset generation: sample (sequential, seeded), label (parallel), write atomically."""

import json
import multiprocessing as mp
import os
import shutil
import sys
import time
from pathlib import Path

import numpy as np

from npfield_ros1.config import to_dict
from npfield_ros1.dataset.config import DatasetConfig
from npfield_ros1.dataset.errors import DatasetError
from npfield_ros1.dataset.labels import LABEL_SCALE, label_plan, plan_kernels
from npfield_ros1.dataset.sampling import load_sources, sample_plans
from npfield_ros1.dataset.store import (FORMAT_VERSION, SHARD_ARRAYS, STRESS_ARRAYS, manifest_digest, partial_path,
                                        sha256_file, shard_file, stress_file, sweep_stale_partials)
from npfield_ros1.geometry import GeometryError, load_footprints

_STATE = {}  # set in the parent before forking workers: read-only in them


def _shapes(cfg: DatasetConfig, n: int):
    s, d, h = cfg.submap_size, cfg.obstacle.headings, cfg.obstacle.horizon
    f, p = len(cfg.footprints), cfg.orientations.per_cell
    return {
        "submaps": ((n, s, s), np.int8),
        "frames": ((n, d, h + 1, s, s), np.int8),
        "obstacles": ((n, d, h + 1, 4), np.float32),  # x, y, heading, speed
        "theta": ((n, s * s, p), np.float32),
        "labels": ((n, cfg.num_variants, f, s * s, p), np.uint16),
        "windows": ((n, 3), np.int32),
    }


def _stress_shapes(cfg: DatasetConfig, n: int):
    base = _shapes(cfg, n)
    d, h = cfg.obstacle.headings, cfg.obstacle.horizon
    lab_shape = (n, d * h) + base["labels"][0][2:]
    return {"frames": base["frames"], "obstacles": base["obstacles"], "labels": (lab_shape, np.uint16)}


def estimate_bytes(cfg: DatasetConfig) -> int:
    tot = 0
    for shp, dt in list(_shapes(cfg, cfg.num_submaps).values()) + list(
        _stress_shapes(cfg, min(cfg.stress_submaps, cfg.num_submaps)).values()
    ):
        tot += int(np.prod(shp)) * np.dtype(dt).itemsize
    return tot


def _label_range(task):
    """Worker: label sub-maps [lo, hi) of shard j straight into the memory-mapped files."""
    j, lo, hi = task
    st = _STATE
    cfg, plans, tmp = st["cfg"], st["plans"], st["tmp"]
    arrays = {n: np.load(tmp / shard_file(j, n), mmap_mode="r+") for n in SHARD_ARRAYS}
    stress = None
    s0 = st["shard_starts"][j]
    for i in range(lo, hi):
        plan = plans[i]
        kernels = plan_kernels(plan, st["polygons"], cfg)
        frames, poses, labels = label_plan(plan, kernels, cfg)
        k = i - s0
        arrays["submaps"][k] = plan.grid
        arrays["frames"][k] = frames
        arrays["obstacles"][k] = poses
        arrays["theta"][k] = st["bins"][i][plan.bin_idx]
        arrays["labels"][k] = labels
        arrays["windows"][k] = (plan.source, plan.row, plan.col)
        if i in st["stress_row"]:
            if stress is None:
                stress = {n: np.load(tmp / stress_file(n), mmap_mode="r+") for n in STRESS_ARRAYS}
            row = st["stress_row"][i]
            sf, sp, sl = label_plan(plan, kernels, cfg, reverse=True)
            stress["frames"][row], stress["obstacles"][row], stress["labels"][row] = sf, sp, sl
    for a in arrays.values():
        a.flush()
    if stress is not None:
        for a in stress.values():
            a.flush()
    return hi - lo


def _splits(cfg: DatasetConfig, n: int, rng: np.random.Generator):
    perm = rng.permutation(n)
    n_train = int(round(cfg.splits.train * n))
    n_val = int(round(cfg.splits.val * n))
    return {
        "train": sorted(int(i) for i in perm[:n_train]),
        "val": sorted(int(i) for i in perm[n_train:n_train + n_val]),
        "test": sorted(int(i) for i in perm[n_train + n_val:]),
    }


def generate(cfg: DatasetConfig, out, overwrite: bool = False, progress: bool = True, log=print) -> dict:
    """Generate the dataset of ``cfg`` into directory ``out``; returns timing/size statistics."""
    from npfield_ros1.dataset.sampling import heading_bins  # noqa: local to keep the module graph flat
    from tqdm import tqdm

    out = Path(out)
    if out.exists() and not overwrite:
        raise DatasetError("%s: output exists (pass --overwrite to replace it)" % out)
    try:
        fps = load_footprints(cfg.resolve(cfg.footprints_file))
    except GeometryError as exc:
        raise DatasetError(str(exc)) from None
    missing = [n for n in cfg.footprints if n not in fps]
    if missing:
        raise DatasetError("footprints: %s not in %s (known: %s)" % (
            ", ".join(missing), cfg.resolve(cfg.footprints_file), ", ".join(fps)))
    polygons = [fps[n].polygon for n in cfg.footprints]
    need = estimate_bytes(cfg)
    out.parent.mkdir(parents=True, exist_ok=True)
    free = shutil.disk_usage(out.parent).free
    if need > free * 0.95:
        raise DatasetError("%s: needs %.2f GB but only %.2f GB are free" % (out.parent, need / 1e9, free / 1e9))

    t0 = time.perf_counter()
    rng = np.random.default_rng(cfg.seed)
    maps, weights, skipped = load_sources(cfg, rng)
    bar = tqdm(total=cfg.num_submaps, desc="sampling", unit="submap", disable=not progress)
    plans = sample_plans(cfg, polygons, rng, maps, weights, bar)
    bar.close()
    splits = _splits(cfg, len(plans), rng)
    stress_ids = splits["test"][: cfg.stress_submaps]
    t_sample = time.perf_counter() - t0

    for stale in sweep_stale_partials(out):  # a killed earlier run's leftovers
        print("removed %s, left by a job that is no longer running" % stale, file=sys.stderr)
    tmp = partial_path(out)
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir()
    try:
        shard_starts = list(range(0, cfg.num_submaps, cfg.shard_submaps))
        shard_counts = [min(cfg.shard_submaps, cfg.num_submaps - s) for s in shard_starts]
        for j, n in enumerate(shard_counts):
            for name, (shape, dt) in _shapes(cfg, n).items():
                np.lib.format.open_memmap(tmp / shard_file(j, name), "w+", dt, shape).flush()
        if stress_ids:
            for name, (shape, dt) in _stress_shapes(cfg, len(stress_ids)).items():
                np.lib.format.open_memmap(tmp / stress_file(name), "w+", dt, shape).flush()
        _STATE.update(cfg=cfg, plans=plans, tmp=tmp, polygons=polygons, shard_starts=shard_starts,
                      stress_row={sid: r for r, sid in enumerate(stress_ids)},
                      bins=[heading_bins(p.angle_offset, cfg.orientations.bins) for p in plans])
        tasks = []
        step = 5  # sub-maps per task: small enough to balance two workers, large enough to amortise IPC
        for j, (s0, n) in enumerate(zip(shard_starts, shard_counts)):
            tasks += [(j, lo, min(lo + step, s0 + n)) for lo in range(s0, s0 + n, step)]
        workers = min(cfg.n_workers(), len(tasks))
        t1 = time.perf_counter()
        bar = tqdm(total=cfg.num_submaps, desc="labelling", unit="submap", disable=not progress)
        if workers > 1:
            with mp.get_context("fork").Pool(workers) as pool:
                for n in pool.imap_unordered(_label_range, tasks):
                    bar.update(n)
                files = [tmp / shard_file(j, a) for j in range(len(shard_counts)) for a in SHARD_ARRAYS]
                files += [tmp / stress_file(a) for a in STRESS_ARRAYS] if stress_ids else []
                digests = dict(zip([f.name for f in files], pool.map(sha256_file, files)))
        else:
            for t in tasks:
                bar.update(_label_range(t))
            files = sorted(tmp.glob("*.npy"))
            digests = {f.name: sha256_file(f) for f in files}
        bar.close()
        t_label = time.perf_counter() - t1
        manifest = {
            "format_version": FORMAT_VERSION,
            "generator": "npfield_ros1.dataset",
            "config": to_dict(cfg),
            "seed": cfg.seed,
            "footprints": {n: fps[n].polygon.tolist() for n in cfg.footprints},
            "sources": [{"name": m.name, "shape": list(m.shape), **{k: str(v) for k, v in m.meta.items()}} for m in maps],
            "skipped_sources": skipped,
            "counts": {
                "submaps": len(plans),
                "variants": cfg.num_variants,
                "footprints": len(cfg.footprints),
                "cells": cfg.submap_size ** 2,
                "orientations_per_cell": cfg.orientations.per_cell,
                "labels": len(plans) * cfg.num_variants * len(cfg.footprints) * cfg.submap_size ** 2
                * cfg.orientations.per_cell,
                "stress_labels": len(stress_ids) * (cfg.num_variants - 1) * len(cfg.footprints)
                * cfg.submap_size ** 2 * cfg.orientations.per_cell,
            },
            "label_encoding": {"dtype": "uint16", "scale": LABEL_SCALE, "max_abs_error": 0.5 / LABEL_SCALE},
            "variant_order": "0 = static; 1 + d*H + (k-1) = direction d, step k",
            "splits": splits,
            "stress_ids": stress_ids,
            "shards": [
                {"count": n, "start": s0, "files": {shard_file(j, a): digests[shard_file(j, a)] for a in SHARD_ARRAYS}}
                for j, (s0, n) in enumerate(zip(shard_starts, shard_counts))
            ],
            "stress": {"files": {stress_file(a): digests[stress_file(a)] for a in STRESS_ARRAYS} if stress_ids else {}},
        }
        manifest["manifest_sha256"] = manifest_digest(manifest)  # verify catches an edited manifest
        with open(tmp / "manifest.json", "w") as f:
            json.dump(manifest, f, indent=1)
        if out.exists():
            old = out.parent / (".%s.old-%d" % (out.name, os.getpid()))
            os.rename(out, old)
            os.rename(tmp, out)
            shutil.rmtree(old)
        else:
            os.rename(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    finally:
        _STATE.clear()
    size = sum(f.stat().st_size for f in out.iterdir())
    stats = {
        "submaps": len(plans), "labels": manifest["counts"]["labels"], "stress_labels": manifest["counts"]["stress_labels"],
        "seconds_sampling": round(t_sample, 2), "seconds_labelling": round(t_label, 2),
        "seconds_total": round(time.perf_counter() - t0, 2), "bytes": size, "workers": workers,
    }
    return stats
