"""Accuracy of a trained model on the test split and on the direction-reversal stress set,
and the comparison figure of the variants' heat maps against the reference."""

import json
import os
from pathlib import Path

import numpy as np
import torch

from npfield_ros1.dataset import PotentialDataset
from npfield_ros1.models.checkpoint import load_model
from npfield_ros1.models.data import BatchSampler
from npfield_ros1.potential import occupancy_mask, potential_field, sdf_cells
from npfield_ros1.plotting import save_figure

NEAR_M = 1.0  # "near" = within 1 m (of an occupied cell, or of the dynamic obstacle)
SPEED_BINS = (0.0, 0.3, 0.8, 1.4)  # m/s: standing, the paper's walker, a stroll, an office walk
SPEED_TOL = 0.05  # m/s: a frame counts for a bin within this of it (the recipe's point masses, and near draws)


def _predict(model, sampler, i, d, f, cells, ps, device):
    """(Q, H) predictions and targets, and (Q, H) distances to the obstacle, for one frame."""
    h = sampler.h
    with torch.no_grad():
        if model.dynamic:
            grid, fp, poses, obs, target, dist = sampler.frame(i, d, f, cells, ps)
            enc = model.encode(torch.from_numpy(grid)[None].to(device), torch.from_numpy(fp)[None].to(device))
            pred = model.query(enc, torch.from_numpy(poses)[None].to(device), torch.from_numpy(obs)[None].to(device))[0]
            return pred.cpu().numpy(), target, dist
        parts = [sampler.frame(i, d, f, cells, ps, step=k) for k in range(1, h + 1)]
        grids = torch.from_numpy(np.stack([p[0] for p in parts])).to(device)
        fps = torch.from_numpy(np.stack([p[1] for p in parts])).to(device)
        poses = torch.from_numpy(np.stack([p[2] for p in parts])).to(device)
        pred = model.query(model.encode(grids, fps), poses)[..., 0].T  # (Q, H)
        return (pred.cpu().numpy(), np.concatenate([p[4] for p in parts], 1),
                np.concatenate([p[5] for p in parts], 1))


def evaluate_split(model, ds: PotentialDataset, split: str, queries: int = 500, device: str = "cpu", seed: int = 0):
    stress = split == "stress"
    sampler = BatchSampler(ds, "test", model.dynamic, seed, stress=stress)
    n_cells = ds.size * ds.size
    n_p = ds.get("theta", int(sampler.ids[0])).shape[1]
    err, near_obs, near_dyn, speeds = [], [], [], []
    for i in sampler.ids:
        sdf = sdf_cells(occupancy_mask(ds.get("submaps", int(i))))
        d_occ_m = np.where(np.isfinite(sdf), np.maximum(sdf + 0.5, 0.0), np.inf).ravel() * ds.resolution
        for d in range(sampler.nd):
            for f in range(len(sampler.fp_images)):
                rng = np.random.default_rng([seed, int(i), d, f])  # the same queries for every model
                cells = rng.integers(0, n_cells, queries)
                ps = rng.integers(0, n_p, queries)
                pred, target, dist = _predict(model, sampler, int(i), d, f, cells, ps, device)
                err.append(pred - target)
                near_obs.append(np.repeat((d_occ_m[cells] <= NEAR_M)[:, None], pred.shape[1], 1))
                near_dyn.append(dist <= NEAR_M)
                obs = ds.stress("obstacles", int(i)) if stress else ds.get("obstacles", int(i))
                speeds.append(np.full(len(cells), float(obs[d, 0, 3])))
    e, no, nd = np.concatenate(err), np.concatenate(near_obs), np.concatenate(near_dyn)
    sp = np.concatenate(speeds)
    ae = np.abs(e)
    per_speed = {}
    for b in SPEED_BINS:
        rows = np.abs(sp - b) <= SPEED_TOL
        if rows.any():
            m_no, m_nd = no[rows], nd[rows]
            per_speed["%.1f" % b] = {
                "samples": int(ae[rows].size), "mae": float(ae[rows].mean()),
                "mae_near_obstacles": float(ae[rows][m_no].mean()) if m_no.any() else None,
                "mae_near_dynamic": float(ae[rows][m_nd].mean()) if m_nd.any() else None,
            }
    return {
        "samples": int(e.size), "mae": float(ae.mean()), "rmse": float(np.sqrt((e ** 2).mean())),
        "mae_near_obstacles": float(ae[no].mean()) if no.any() else None,
        "mae_near_dynamic": float(ae[nd].mean()) if nd.any() else None,
        "mae_per_step": [float(v) for v in ae.mean(0)],
        "per_speed": per_speed,  # m/s bin -> the same errors on the frames within SPEED_TOL of it
    }


def evaluate(model_path, data_dir, queries: int = 500, device: str = "cpu", threads: int = 2) -> dict:
    torch.set_num_threads(threads)
    model, blob = load_model(model_path, device=device)
    ds = PotentialDataset(data_dir)
    out = {"model": str(model_path), "variant": model.variant, "data": str(data_dir), "queries_per_frame": queries,
           "test": evaluate_split(model, ds, "test", queries, device)}
    if ds.stress_ids:
        out["stress"] = evaluate_split(model, ds, "stress", queries, device)
        out["stress_over_test_mae"] = out["stress"]["mae"] / max(out["test"]["mae"], 1e-12)
    return out


def format_speed_table(results) -> str:
    """Near-dynamic-obstacle MAE (and near-obstacle MAE) per speed bin, test split."""
    bins = ["%.1f" % b for b in SPEED_BINS]
    rows = ["| variant | " + " | ".join("%s m/s near dynamic (near obstacles)" % b for b in bins) + " |",
            "|---|" + "---|" * len(bins)]
    for r in results:
        ps = r["test"].get("per_speed", {})
        cells = []
        for b in bins:
            m = ps.get(b)
            cells.append("%.4f (%.4f)" % (m["mae_near_dynamic"] or float("nan"), m["mae_near_obstacles"] or float("nan"))
                         if m else "-")
        rows.append("| %s | %s |" % (r["variant"], " | ".join(cells)))
    return "\n".join(rows)


def format_table(results) -> str:
    rows = ["| variant | split | MAE | RMSE | MAE near obstacles | MAE near dynamic | MAE step 1 | MAE step H |",
            "|---|---|---|---|---|---|---|---|"]
    for r in results:
        for split in ("test", "stress"):
            if split in r:
                m = r[split]
                rows.append("| %s | %s | %.4f | %.4f | %.4f | %.4f | %.4f | %.4f |" % (
                    r["variant"], split, m["mae"], m["rmse"], m["mae_near_obstacles"] or float("nan"),
                    m["mae_near_dynamic"] or float("nan"), m["mae_per_step"][0], m["mae_per_step"][-1]))
    return "\n".join(rows)


def comparison_figure(model_paths, data_dir, out, submap: int = None, direction: int = 0, footprint: int = 0,
                      heading: float = 0.0, device: str = "cpu"):
    """Heat maps (all cell centres, one heading) of each model next to the exact reference,
    at steps 1 and H of one held-out scenario, with footprint and obstacle drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    from npfield_ros1.geometry import rectangle_polygon, transform_points

    ds = PotentialDataset(data_dir)
    i = ds.split("test")[0] if submap is None else submap
    names = list(ds.footprints)
    poly = np.asarray(ds.footprints[names[footprint]])
    h = ds.config["obstacle"]["horizon"]
    frames, obs = ds.get("frames", i), ds.get("obstacles", i)
    xy = ds.cell_centres()
    poses = np.column_stack([xy, np.full(len(xy), heading)]).astype(np.float32)
    sampler = BatchSampler(ds, "test", True, 0)
    fp = torch.from_numpy(sampler.fp_images[footprint])
    columns = [("reference", None)] + [(Path(p).stem, load_model(p, device=device)[0]) for p in model_paths]
    fig, axes = plt.subplots(2, len(columns), figsize=(3.6 * len(columns), 7), squeeze=False)
    s, res = ds.size, ds.resolution
    ext = (0, s * res, 0, s * res)
    rect = rectangle_polygon(ds.config["obstacle"]["length"], ds.config["obstacle"]["width"])
    for row, k in enumerate((1, h)):
        for col, (name, model) in enumerate(columns):
            if model is None:
                field = potential_field(frames[direction, k], res, poly, heading)
            else:
                with torch.no_grad():
                    p = torch.from_numpy(poses)[None]
                    if model.dynamic:
                        enc = model.encode(torch.from_numpy(np.array(frames[direction, 0]))[None], fp[None])
                        field = model.query(enc, p, torch.from_numpy(np.array(obs[direction, 0]))[None])[0, :, k - 1]
                    else:
                        enc = model.encode(torch.from_numpy(np.array(frames[direction, k]))[None], fp[None])
                        field = model.query(enc, p)[0, :, 0]
                field = field.numpy().reshape(s, s)
            ax = axes[row, col]
            ax.imshow(field, cmap="inferno", vmin=0, vmax=1, origin="lower", extent=ext)
            ax.add_patch(Polygon(transform_points(rect, obs[direction, k, :3]), closed=True, fill=False, ec="cyan"))
            ax.plot(obs[direction, : k + 1, 0], obs[direction, : k + 1, 1], "c.-", ms=2, lw=0.8)
            ax.add_patch(Polygon(transform_points(poly, (1.0, 1.0, heading)), closed=True, fill=False, ec="lime"))
            ax.set_xlim(0, s * res)
            ax.set_ylim(0, s * res)
            ax.set_title("%s, step %d" % (name, k))
    return save_figure(fig, out, dpi=80)


def write_json(obj, path) -> None:
    path = Path(path)
    tmp = path.parent / (".%s.partial-%d" % (path.name, os.getpid()))
    tmp.write_text(json.dumps(obj, indent=1) + "\n")
    os.replace(tmp, path)


__all__ = ["evaluate", "evaluate_split", "format_table", "format_speed_table", "comparison_figure", "write_json"]
