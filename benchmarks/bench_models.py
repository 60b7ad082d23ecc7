#!/usr/bin/env python3
"""Benchmark: accuracy and CPU latency of the shipped models (and the paper-sized GPT's latency).

Accuracy: ``npfield evaluate`` on the test split and the reversal stress set (fixed 500
queries per frame, seed 0), overall and per walker-speed bin. Latency (2 threads):
``encode`` of one sub-map with one obstacle (1.2 m/s), and ``potential`` + Jacobian of
N = 10 poses over the horizon (the MPC calls ``stage_potential``, also reported). Writes benchmarks/results/models.json and
models/<variant>.metrics.json.
"""

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))

from npfield_ros1.geometry import load_footprints  # noqa: E402


def latency(npf, reps=200):
    fp = load_footprints(REPO / "config" / "footprints.yaml")["husky_folded"].polygon
    rng = np.random.default_rng(0)
    grid = np.where(rng.random((50, 50)) < 0.05, 100, 0).astype(np.int8)
    obs = np.array([[1.5, 3.0, 0.4, 1.2]])  # x, y, heading, speed: a walker at 1.2 m/s
    poses = np.column_stack([np.linspace(1, 4, 10), np.full(10, 2.5), np.linspace(-1, 1, 10)])
    for _ in range(10):
        ctx = npf.encode(grid, fp, obs)
        ctx.potential(poses)
        ctx.stage_potential(poses)
    out = {}
    for name, fn in [("encode_ms", lambda: npf.encode(grid, fp, obs)),
                     ("potential_jacobian_n10_ms", lambda: ctx.potential(poses)),
                     ("stage_potential_jacobian_ms", lambda: ctx.stage_potential(poses))]:
        ts = []
        for _ in range(reps):
            t = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t)
        out[name] = round(float(np.median(ts)) * 1e3, 3)
        out[name.replace("_ms", "_p95_ms")] = round(float(np.percentile(ts, 95)) * 1e3, 3)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", default=str(REPO / "data" / "npfield"), help="dataset for accuracy (skipped if absent)")
    ap.add_argument("--queries", type=int, default=500)
    args = ap.parse_args()
    import torch

    from npfield_ros1.config import from_dict
    from npfield_ros1.models import GPTConfig, build_model
    from npfield_ros1.models.evaluate import evaluate, format_speed_table, format_table, write_json
    from npfield_ros1.models.inference import NeuralPotential

    torch.set_num_threads(2)
    results, evals = {}, []
    for variant in ("static_mlp", "dynamic_mlp", "gpt"):
        path = REPO / "models" / ("%s.pt" % variant)
        if not path.exists():
            print("skip %s: %s missing" % (variant, path))
            continue
        npf = NeuralPotential.load(path, threads=2)
        r = {"params": sum(p.numel() for p in npf.model.parameters()), "file_mb": round(path.stat().st_size / 1e6, 2)}
        r.update(latency(npf))
        if Path(args.data).is_dir():
            ev = evaluate(path, args.data, queries=args.queries, threads=2)
            evals.append(ev)
            r["accuracy"] = ev
            write_json(ev, REPO / "models" / ("%s.metrics.json" % variant))
        results[variant] = r
        print(variant, json.dumps({k: v for k, v in r.items() if k != "accuracy"}))
    paper = build_model("gpt", from_dict(GPTConfig, {"d_model": 576, "n_layer": 4, "n_head": 4})).eval()
    npf = NeuralPotential(paper, threads=2)
    r = {"params": sum(p.numel() for p in paper.parameters()), "note": "untrained; latency only"}
    r.update(latency(npf, reps=50))
    results["gpt_paper_576x4"] = r
    print("gpt_paper", json.dumps(r))
    if evals:
        print(format_table(evals))
        print(format_speed_table(evals))
    out = REPO / "benchmarks" / "results" / "models.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=1) + "\n")


if __name__ == "__main__":
    main()
