#!/usr/bin/env python3
"""Benchmark: the full paper-scale dataset (config/dataset.yaml, seed 0) on this machine.

Reports wall time, peak resident memory of the whole process tree (sampled every 50 ms
from /proc), bytes on disk, and the label quantisation error; writes
benchmarks/results/dataset.json. Usage: python benchmarks/bench_dataset.py [--keep DIR]
"""

import argparse
import json
import os
import platform
import shutil
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))

from npfield_ros1.dataset import DatasetConfig, PotentialDataset, generate  # noqa: E402


def tree_rss_bytes(pid: int) -> int:
    """Sum of RSS of ``pid`` and its descendants."""
    total, todo = 0, [pid]
    while todo:
        p = todo.pop()
        try:
            with open("/proc/%d/status" % p) as f:
                for line in f:
                    if line.startswith("VmRSS:"):
                        total += int(line.split()[1]) * 1024
            with open("/proc/%d/task/%d/children" % (p, p)) as f:
                todo += [int(c) for c in f.read().split()]
        except (FileNotFoundError, ProcessLookupError):
            pass
    return total


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--config", default=str(REPO / "config" / "dataset.yaml"))
    ap.add_argument("--submaps", type=int, default=None)
    ap.add_argument("--keep", default=None, help="keep the dataset in this directory")
    args = ap.parse_args()
    cfg = DatasetConfig.from_yaml(args.config, num_submaps=args.submaps)
    work = Path(tempfile.mkdtemp(prefix="npfield-bench-", dir=str(REPO / "out") if (REPO / "out").is_dir() else None))
    out = Path(args.keep) if args.keep else work / "dataset"
    peak = [0]
    stop = threading.Event()

    def sample():
        while not stop.is_set():
            peak[0] = max(peak[0], tree_rss_bytes(os.getpid()))
            time.sleep(0.05)

    th = threading.Thread(target=sample, daemon=True)
    th.start()
    t0 = time.perf_counter()
    try:
        stats = generate(cfg, out, overwrite=True, progress=True)
    finally:
        stop.set()
        th.join()
    wall = time.perf_counter() - t0
    ds = PotentialDataset(out)
    result = {
        "machine": "%s, %d cores, %s" % (platform.processor() or platform.machine(), os.cpu_count(), platform.python_version()),
        "submaps": stats["submaps"],
        "labels": stats["labels"],
        "stress_labels": stats["stress_labels"],
        "wall_s": round(wall, 1),
        "sampling_s": stats["seconds_sampling"],
        "labelling_and_checksums_s": stats["seconds_labelling"],
        "labels_per_s": int((stats["labels"] + stats["stress_labels"]) / wall),
        "peak_rss_gb": round(peak[0] / 1e9, 3),
        "disk_gb": round(stats["bytes"] / 1e9, 3),
        "label_dtype": ds.manifest["label_encoding"]["dtype"],
        "max_quantisation_error": ds.manifest["label_encoding"]["max_abs_error"],
        "skipped_sources": ds.manifest["skipped_sources"],
        "workers": stats["workers"],
    }
    print(json.dumps(result, indent=1))
    res_dir = REPO / "benchmarks" / "results"
    res_dir.mkdir(parents=True, exist_ok=True)
    (res_dir / "dataset.json").write_text(json.dumps(result, indent=1) + "\n")
    if not args.keep:
        shutil.rmtree(work)


if __name__ == "__main__":
    main()
