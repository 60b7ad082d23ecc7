"""Export to a flat table with the paper's fields, one row per label.

Columns: submap_id, x, y, theta (query pose, sub-map frame [m, rad]), obs_x, obs_y,
obs_theta (obstacle pose at that step), obs_speed (its speed [m/s]; all four NaN for the
static variant), direction (-1 for static), footprint (index into the manifest's footprints), step (0 static, 1..H), potential.
"""

import os
import sys
from pathlib import Path

import numpy as np

from npfield_ros1.dataset.errors import DatasetError
from npfield_ros1.dataset.store import PotentialDataset, partial_path, sweep_stale_partials

COLUMNS = ("submap_id", "x", "y", "theta", "obs_x", "obs_y", "obs_theta", "obs_speed", "direction", "footprint", "step",
           "potential")
ROW_DTYPE = np.dtype([
    ("submap_id", "<i4"), ("x", "<f4"), ("y", "<f4"), ("theta", "<f4"), ("obs_x", "<f4"), ("obs_y", "<f4"),
    ("obs_theta", "<f4"), ("obs_speed", "<f4"), ("direction", "<i2"), ("footprint", "<i1"), ("step", "<i1"), ("potential", "<f4"),
])


def submap_rows(ds: PotentialDataset, i: int) -> np.ndarray:
    """All labels of sub-map ``i`` as a structured array of ROW_DTYPE."""
    labels = ds.labels(i)  # (V, F, C, P)
    theta = ds.get("theta", i)  # (C, P)
    obs = ds.get("obstacles", i)  # (D, H+1, 4)
    v_n, f_n, c_n, p_n = labels.shape
    hz = obs.shape[1] - 1
    xy = ds.cell_centres()
    rows = np.empty((v_n, f_n, c_n, p_n), dtype=ROW_DTYPE)
    rows["submap_id"] = i
    rows["x"] = xy[None, None, :, None, 0]
    rows["y"] = xy[None, None, :, None, 1]
    rows["theta"] = theta[None, None]
    rows["footprint"] = np.arange(f_n)[None, :, None, None]
    rows["potential"] = labels
    direction = np.array([-1] + [v // hz for v in range(v_n - 1)])
    step = np.array([0] + [v % hz + 1 for v in range(v_n - 1)])
    rows["direction"] = direction[:, None, None, None]
    rows["step"] = step[:, None, None, None]
    pose = np.full((v_n, 4), np.nan, dtype=np.float32)
    pose[1:] = obs[direction[1:], step[1:]]
    for j, name in enumerate(("obs_x", "obs_y", "obs_theta", "obs_speed")):
        rows[name] = pose[:, j, None, None, None]
    return rows.reshape(-1)


def export(data_dir, out, split: str = "test", limit: int = 0, fmt: str = "") -> int:
    """Write the rows of ``split`` (``all`` for every sub-map) to ``out`` (.csv or .npy).

    ``limit`` > 0 caps the number of sub-maps. Written to a temporary file and renamed,
    so a failed export leaves nothing behind. Returns the number of rows.
    """
    ds = PotentialDataset(data_dir)
    out = Path(out)
    fmt = fmt or out.suffix.lstrip(".").lower()
    if fmt not in ("csv", "npy"):
        raise DatasetError("%s: export format must be csv or npy" % out)
    ids = list(range(len(ds))) if split == "all" else ds.split(split)
    if limit > 0:
        ids = ids[:limit]
    for stale in sweep_stale_partials(out):  # a killed earlier run's leftovers
        print("removed %s, left by a job that is no longer running" % stale, file=sys.stderr)
    tmp = partial_path(out)
    n = 0
    try:
        if fmt == "npy":
            total = sum(len(submap_rows(ds, i)) for i in ids[:1]) * len(ids)
            arr = np.lib.format.open_memmap(tmp, "w+", ROW_DTYPE, (total,))
            for i in ids:
                r = submap_rows(ds, i)
                arr[n:n + len(r)] = r
                n += len(r)
            arr.flush()
            del arr
        else:
            fmt_row = ",".join(["%d"] + ["%.6g"] * 7 + ["%d", "%d", "%d", "%.6f"])
            with open(tmp, "w") as f:
                f.write(",".join(COLUMNS) + "\n")
                for i in ids:
                    r = submap_rows(ds, i)
                    np.savetxt(f, np.column_stack([r[c].astype(np.float64) for c in COLUMNS]), fmt=fmt_row)
                    n += len(r)
        os.replace(tmp, out)
    except BaseException:
        if tmp.exists():
            tmp.unlink()
        raise
    return n
