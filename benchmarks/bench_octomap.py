"""OctoMap reading and projection on a building-sized map (seeded): an office floor from the
package's generator (25.6 x 25.6 m) extruded at 5 cm, walls and furniture 0-2.5 m high, a
table top at 0.75 m in every room, the free space observed from 0.1 to 1.0 m.
Writes .bt and .ot, then times load_octomap and the projection per footprint band.

    python benchmarks/bench_octomap.py [--out DIR]
"""

import argparse
import resource
import tempfile
import time
from pathlib import Path

import numpy as np

from npfield_ros1.maps import office_map
from npfield_ros1.maps.octomap import HeightBand, OctoMap, footprint_bands, load_octomap
from npfield_ros1.resources import config_file

VOXEL = 0.05


def building(seed=0):
    rng = np.random.default_rng(seed)
    floor = office_map(rng, 25.6, VOXEL)
    rows, cols = np.nonzero(floor.data >= 50)
    free_r, free_c = np.nonzero(floor.data < 50)
    xy_occ = np.column_stack([cols, rows]) * VOXEL + VOXEL / 2
    xy_free = np.column_stack([free_c, free_r]) * VOXEL + VOXEL / 2
    zs = np.arange(0, 2.5, VOXEL) + VOXEL / 2
    walls = np.concatenate([np.column_stack([xy_occ, np.full(len(xy_occ), z)]) for z in zs])
    # Table tops: 1.2 x 0.6 m slabs at 0.70-0.80 m over free floor, 30 of them.
    tops = []
    for _ in range(30):
        i = rng.integers(len(xy_free))
        x0, y0 = xy_free[i]
        gx, gy = np.meshgrid(np.arange(x0, x0 + 1.2, VOXEL), np.arange(y0, y0 + 0.6, VOXEL))
        for z in (0.725, 0.775):
            tops.append(np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, z)]))
    free = np.concatenate([np.column_stack([xy_free, np.full(len(xy_free), z)]) for z in zs[2:20]])
    return np.concatenate([walls] + tops), free


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="")
    args = ap.parse_args()
    out = Path(args.out or tempfile.mkdtemp(prefix="bench_octomap_"))
    out.mkdir(parents=True, exist_ok=True)
    t = time.perf_counter()
    occ, free = building()
    omap = OctoMap.from_points(VOXEL, occ, free)
    print("built from %d occupied + %d free points in %.1f s" % (len(occ), len(free), time.perf_counter() - t))
    omap.write(out / "office.ot")
    omap.write(out / "office.bt")
    bands = footprint_bands(config_file("footprints.yaml"))
    for name in ("office.bt", "office.ot"):
        p = out / name
        t = time.perf_counter()
        m = load_octomap(p)
        t_read = time.perf_counter() - t
        print("%s: %.1f MB, %d nodes, read %.3f s" % (name, p.stat().st_size / 1e6, m.num_nodes, t_read))
        for fp, band in bands.items():
            for res in (0.05, 0.1):
                t = time.perf_counter()
                g = m.project(band, res)
                dt = time.perf_counter() - t
                print("  %s [%g, %g] at %g m: %d x %d cells, %d occupied, %.3f s"
                      % (fp, band.z_min, band.z_max, res, g.shape[1], g.shape[0], int((g.data >= 50).sum()), dt))
    print("peak RSS %.0f MB" % (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024))


if __name__ == "__main__":
    main()
