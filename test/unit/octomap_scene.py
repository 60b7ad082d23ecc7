"""A small room built as an OctoMap with the library itself (through the package's
binding), with the cells each footprint band must project to, worked out from the
objects' boxes alone.

Objects are boxes in whole 0.1 m cells (x, y) and 0.05 m voxels (z), so that the expected
projection at 0.1 m is exact:

* walls along y = 0 and y = 3 m, 0 to 1.5 m high (both bands);
* the floor's voxels, 0 to 0.05 m (neither band: below z_min 0.10);
* a table: top 0.70-0.80 m over x 1.0-2.0, y 1.0-1.6 m (the arm band only), four 0.1 m
  legs at its corners, 0.05-0.70 m (both bands);
* a low box 0.05-0.30 m at x 3.0-3.2, y 2.0-2.2 m (both: the body hits it);
* a shelf 1.20-1.40 m at x 0.2-0.6, y 2.4-2.8 m (neither: above the arm);
* a free-space sweep at 0.30 m over x 0.5-3.5, y 0.5-2.5 m (observed free where nothing
  occupies it).
"""

import numpy as np

VOXEL = 0.05
CELL = 0.1
ROWS, COLS = 30, 40  # the room's extent at 0.1 m: 4 x 3 m from the origin
FOLDED_BAND = (0.10, 0.60)
ARM_BAND = (0.10, 1.00)

# name: (col0, col1, row0, row1, z0, z1) in 0.1 m cells [col0, col1) x [row0, row1) and metres
OBJECTS = {
    "wall_south": (0, 40, 0, 1, 0.05, 1.50),
    "wall_north": (0, 40, 29, 30, 0.05, 1.50),
    "floor": (0, 40, 0, 30, 0.00, 0.05),
    "table_top": (10, 20, 10, 16, 0.70, 0.80),
    "leg_sw": (10, 11, 10, 11, 0.05, 0.70),
    "leg_se": (19, 20, 10, 11, 0.05, 0.70),
    "leg_nw": (10, 11, 15, 16, 0.05, 0.70),
    "leg_ne": (19, 20, 15, 16, 0.05, 0.70),
    "box": (30, 32, 20, 22, 0.05, 0.30),
    "shelf": (2, 6, 24, 28, 1.20, 1.40),
}
FREE = (5, 35, 5, 25, 0.30)  # cols, rows, the sweep's height


def _voxel_centres(c0, c1, r0, r1, z0, z1):
    xs = np.arange(round(c0 * CELL / VOXEL), round(c1 * CELL / VOXEL)) * VOXEL + VOXEL / 2
    ys = np.arange(round(r0 * CELL / VOXEL), round(r1 * CELL / VOXEL)) * VOXEL + VOXEL / 2
    zs = np.arange(round(z0 / VOXEL), round(z1 / VOXEL)) * VOXEL + VOXEL / 2
    return np.stack(np.meshgrid(xs, ys, zs, indexing="ij"), -1).reshape(-1, 3)


def room_points():
    occupied = np.concatenate([_voxel_centres(*box) for box in OBJECTS.values()])
    c0, c1, r0, r1, z = FREE
    free = _voxel_centres(c0, c1, r0, r1, z, z + VOXEL)
    taken = {tuple(np.floor(p / VOXEL).astype(int)) for p in occupied}
    free = np.array([p for p in free if tuple(np.floor(p / VOXEL).astype(int)) not in taken])
    return occupied, free


def room_octomap(color=False):
    from npfield_ros1.maps.octomap import OctoMap

    occupied, free = room_points()
    return OctoMap.from_points(VOXEL, occupied, free, color)


def expected_grid(band):
    """(ROWS, COLS) int8: 100 under an object overlapping the band, else 0 under the free
    sweep when the band holds its height, else -1."""
    lo, hi = band
    g = np.full((ROWS, COLS), -1, np.int8)
    c0, c1, r0, r1, z = FREE
    if z < hi and z + VOXEL > lo:
        g[r0:r1, c0:c1] = 0
    for c0, c1, r0, r1, z0, z1 in OBJECTS.values():
        if z0 < hi and z1 > lo:
            g[r0:r1, c0:c1] = 100
    return g
