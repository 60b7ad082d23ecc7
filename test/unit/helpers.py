"""Brute-force reference implementations and shared constants for the unit tests."""
import math
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
FOLDED = [[-0.5, -0.33], [0.5, -0.33], [0.5, 0.33], [-0.5, 0.33]]
ARM = [[-0.5, -0.33], [0.5, -0.33], [0.5, -0.10], [1.1, -0.10], [1.1, 0.10], [0.5, 0.10], [0.5, 0.33], [-0.5, 0.33]]


def doorway_room(width):
    """An 8 x 8 m room (0.1 m cells) split at y = 4 m by a 0.3 m wall with a doorway
    ``width`` wide centred on x = 4 m, a cell edge."""
    from npfield_ros1.maps import GridMap

    data = np.zeros((80, 80), np.int8)
    lo, hi = int(round((4.0 - width / 2) / 0.1)), int(round((4.0 + width / 2) / 0.1))
    data[39:42, :lo] = data[39:42, hi:] = 100
    return GridMap(data, 0.1)


def brute_inside(px, py, poly, tol=1e-9):
    """Scalar closed point-in-polygon: winding number, or within tol of an edge."""
    n = len(poly)
    wn = 0
    for i in range(n):
        ax, ay = poly[i]
        bx, by = poly[(i + 1) % n]
        ex, ey = bx - ax, by - ay
        t = max(0.0, min(1.0, ((px - ax) * ex + (py - ay) * ey) / (ex * ex + ey * ey)))
        if math.hypot(px - (ax + t * ex), py - (ay + t * ey)) <= tol:
            return True
        cross = ex * (py - ay) - ey * (px - ax)
        if ay <= py < by and cross > 0:
            wn += 1
        elif by <= py < ay and cross < 0:
            wn -= 1
    return wn != 0


_SDF_CACHE = {}


def brute_sdf(occ):
    """SDF in cells by all-pairs distances between cell centres (memoised per grid)."""
    key = (occ.shape, occ.tobytes())
    if key not in _SDF_CACHE:
        _SDF_CACHE[key] = _brute_sdf(occ)
    return _SDF_CACHE[key]


def _brute_sdf(occ):
    from scipy.spatial.distance import cdist

    rr, cc = np.indices(occ.shape)
    pts = np.stack([rr.ravel(), cc.ravel()], 1).astype(float)
    flat = occ.ravel()
    if not flat.any():
        return np.full(occ.shape, np.inf)
    out = np.empty(len(flat))
    out[~flat] = cdist(pts[~flat], pts[flat]).min(1) - 0.5
    out[flat] = -(cdist(pts[flat], pts[~flat]).min(1) - 0.5) if (~flat).any() else -np.inf
    return out.reshape(occ.shape)


def brute_footprint_potential(grid, res, poly, pose, w1=1 / math.pi, w2=0.5):
    occ = (grid >= 50) | (grid < 0)
    sdf = brute_sdf(occ)
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    best = None
    h, w = grid.shape
    for r in range(h):
        for col in range(w):
            dx, dy = (col + 0.5) * res - x, (r + 0.5) * res - y
            if brute_inside(c * dx + s * dy, -s * dx + c * dy, poly):
                j = w1 * (math.pi / 2 + math.atan(w2 - w2 * sdf[r, col]))
                best = j if best is None else max(best, j)
    if best is None:
        r, col = int(math.floor(y / res)), int(math.floor(x / res))
        best = w1 * (math.pi / 2 + math.atan(w2 - w2 * sdf[r, col]))
    return best


def load_launch(name, *args):
    """(nodes by full name, parameter values) of ``launch/<name>`` as roslaunch's parser
    reads it with ``args`` (``arg:=value``); remappings as tuples."""
    import roslaunch.config
    import roslaunch.xmlloader

    config = roslaunch.config.ROSLaunchConfig()
    roslaunch.xmlloader.XmlLoader().load(str(REPO / "launch" / name), config, argv=list(args), verbose=False)
    nodes = {(n.namespace.rstrip("/") + "/" + n.name): n for n in config.nodes}
    for n in nodes.values():
        n.remap_args = [tuple(r) for r in n.remap_args]
    return nodes, {k: p.value for k, p in config.params.items()}
