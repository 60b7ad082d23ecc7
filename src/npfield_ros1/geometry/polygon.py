"""Polygons and point-in-polygon tests with a boundary tolerance.

The reference potentials count a cell when its centre lies inside *or on the boundary*
of the footprint (tolerance 1e-9 m), so the test here is "even-odd inside, or within
``tol`` of an edge". That closed-set semantics is why shapely's ``contains`` (open
interior) is not used.
"""

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Sequence, Union

import numpy as np

from npfield_ros1.config import load_yaml
from npfield_ros1.geometry.errors import GeometryError
from npfield_ros1.resources import config_file

BOUNDARY_TOL_M = 1e-9  # the dataset definition's tolerance for "on the boundary"
# The package's footprint definitions (config/ at the repository / package root).
DEFAULT_FOOTPRINTS = str(config_file("footprints.yaml", strict=False))


def _segments_intersect(p1, p2, q1, q2) -> bool:
    """Proper or touching intersection of segments p1p2 and q1q2."""

    def orient(a, b, c):
        v = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        return 0 if abs(v) < 1e-15 else (1 if v > 0 else -1)

    def on_seg(a, b, c):
        return min(a[0], b[0]) - 1e-15 <= c[0] <= max(a[0], b[0]) + 1e-15 and min(
            a[1], b[1]
        ) - 1e-15 <= c[1] <= max(a[1], b[1]) + 1e-15

    o1, o2 = orient(p1, p2, q1), orient(p1, p2, q2)
    o3, o4 = orient(q1, q2, p1), orient(q1, q2, p2)
    if o1 != o2 and o3 != o4:
        return True
    return (
        (o1 == 0 and on_seg(p1, p2, q1))
        or (o2 == 0 and on_seg(p1, p2, q2))
        or (o3 == 0 and on_seg(q1, q2, p1))
        or (o4 == 0 and on_seg(q1, q2, p2))
    )


def validate_polygon(vertices, name: str = "polygon") -> np.ndarray:
    """Return ``vertices`` as a counter-clockwise ``(K, 2)`` float64 array.

    Raises :class:`GeometryError` naming ``name`` when the polygon is empty, has fewer
    than three vertices, non-finite coordinates, zero area or self-intersections.
    """
    try:
        poly = np.asarray(vertices, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise GeometryError("%s: vertices are not numeric (%s)" % (name, exc)) from None
    if poly.size == 0:
        raise GeometryError("%s: polygon is empty" % name)
    if poly.ndim != 2 or poly.shape[1] != 2:
        raise GeometryError("%s: expected a list of [x, y] pairs, got shape %s" % (name, poly.shape))
    if len(poly) < 3:
        raise GeometryError("%s: a polygon needs at least 3 vertices, got %d" % (name, len(poly)))
    if not np.all(np.isfinite(poly)):
        raise GeometryError("%s: vertices must be finite" % name)
    if len(poly) > 3 and np.allclose(poly[0], poly[-1]):
        poly = poly[:-1]  # a closed ring (first vertex repeated, as GeoJSON and some YAML files write it)
    k = len(poly)
    for i in range(k):
        for j in range(i + 1, k):
            if j == i + 1 or (i == 0 and j == k - 1):
                continue  # adjacent edges share a vertex by construction
            if _segments_intersect(poly[i], poly[(i + 1) % k], poly[j], poly[(j + 1) % k]):
                raise GeometryError("%s: polygon is self-intersecting (edges %d and %d)" % (name, i, j))
    x, y = poly[:, 0], poly[:, 1]
    area2 = float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
    if abs(area2) < 1e-12:
        raise GeometryError("%s: polygon has zero area" % name)
    return poly if area2 > 0 else poly[::-1].copy()


def validate_pose(pose, name: str = "pose") -> np.ndarray:
    """Return ``pose`` as float64 ``(..., 3)``; rejects NaN/inf with a GeometryError."""
    arr = np.asarray(pose, dtype=np.float64)
    if arr.shape[-1:] != (3,):
        raise GeometryError("%s: expected (x, y, theta), got shape %s" % (name, arr.shape))
    if not np.all(np.isfinite(arr)):
        raise GeometryError("%s: pose contains NaN or infinite values" % name)
    return arr


def transform_points(points_base: np.ndarray, pose) -> np.ndarray:
    """Map ``(K, 2)`` body-frame points to the parent frame of ``pose = (x, y, theta)``;
    for poses ``(..., 3)``, the points under each of them: ``(..., K, 2)``."""
    pts = np.asarray(points_base, dtype=np.float64)
    poses = np.asarray(pose, dtype=np.float64)
    if poses.ndim > 1:
        x, y, th = (poses[..., i, None] for i in range(3))  # (..., 1)
        c, s = np.cos(th), np.sin(th)
    else:  # one pose: plain floats, the common call and the cheaper one
        x, y, th = poses
        c, s = math.cos(th), math.sin(th)
    return np.stack([x + c * pts[:, 0] - s * pts[:, 1], y + s * pts[:, 0] + c * pts[:, 1]], axis=-1)


def points_in_polygon(points: np.ndarray, polygon: np.ndarray, tol: float = BOUNDARY_TOL_M) -> np.ndarray:
    """Closed point-in-polygon test, vectorised.

    points: (..., 2) in the polygon's frame [m]; polygon: (K, 2). Returns a bool array of
    shape ``points.shape[:-1]``: True inside (even-odd rule) or within ``tol`` of an edge.
    """
    pts = np.asarray(points, dtype=np.float64)
    px, py = pts[..., 0, None], pts[..., 1, None]  # (..., 1)
    a = polygon
    b = np.roll(polygon, -1, axis=0)
    ax, ay, bx, by = a[:, 0], a[:, 1], b[:, 0], b[:, 1]  # (K,)
    # Even-odd crossings of a ray towards +x.
    straddle = (ay > py) != (by > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = ax + (py - ay) * (bx - ax) / (by - ay)
    inside = np.logical_xor.reduce(straddle & (px < x_cross), axis=-1)
    # Distance to each edge for the boundary tolerance.
    ex, ey = bx - ax, by - ay
    len2 = ex * ex + ey * ey
    t = np.clip(((px - ax) * ex + (py - ay) * ey) / len2, 0.0, 1.0)
    dx, dy = px - (ax + t * ex), py - (ay + t * ey)
    on_edge = np.any(dx * dx + dy * dy <= tol * tol, axis=-1)
    return inside | on_edge


def polygon_cells(polygon: np.ndarray, origin, resolution: float, shape):
    """(rows, cols) of the cells of a (H, W) grid whose centre lies in ``polygon`` (closed
    test); the grid's cell (0, 0) has its lower-left corner at ``origin``, all in one frame."""
    poly = np.asarray(polygon, dtype=np.float64)
    o = np.asarray(origin, dtype=np.float64)
    c0, r0 = np.maximum(np.floor((poly.min(0) - o) / resolution).astype(int), 0)
    c1, r1 = np.ceil((poly.max(0) - o) / resolution).astype(int)
    r1, c1 = min(r1, shape[0]), min(c1, shape[1])
    if r0 >= r1 or c0 >= c1:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    rr, cc = (a.ravel() for a in np.mgrid[r0:r1, c0:c1])
    inside = points_in_polygon(o + (np.column_stack([cc, rr]) + 0.5) * resolution, poly)
    return rr[inside], cc[inside]


def rectangle_polygon(length: float, width: float) -> np.ndarray:
    """Axis-aligned rectangle centred at the origin, ``length`` along +x. (4, 2) CCW."""
    hl, hw = 0.5 * length, 0.5 * width
    return np.array([[-hl, -hw], [hl, -hw], [hl, hw], [-hl, hw]], dtype=np.float64)


@dataclass(frozen=True)
class Footprint:
    """A named robot footprint: CCW polygon in ``base_link`` [m]."""

    name: str
    polygon: np.ndarray  # (K, 2) metres, base_link

    @property
    def radius(self) -> float:
        """Circumscribed radius about base_link [m]."""
        return float(np.max(np.hypot(self.polygon[:, 0], self.polygon[:, 1])))

    @property
    def width(self) -> float:
        """Extent across the body (y) [m]: Theta* inflates by half of it."""
        return float(self.polygon[:, 1].max() - self.polygon[:, 1].min())

    def image(self, size: int = 50, resolution: float = 0.1) -> np.ndarray:
        """Rasterise to a ``(size, size)`` uint8 image with base_link at the image centre.

        A cell is 1 when its centre lies in the footprint at pose (centre, centre, 0);
        rows are y, columns are x, as in the occupancy sub-maps.
        """
        centre = 0.5 * size * resolution
        coords = (np.arange(size) + 0.5) * resolution - centre
        xx, yy = np.meshgrid(coords, coords)  # (size, size), [row=y, col=x]
        img = points_in_polygon(np.stack([xx, yy], axis=-1), self.polygon).astype(np.uint8)
        if not img.any():
            raise GeometryError("footprint %s: rasterises to an empty image" % self.name)
        return img


def load_footprints(path: Union[str, Path]) -> Dict[str, Footprint]:
    """Read a footprints YAML (``footprints: {name: [[x, y], ...]}``), validating each."""
    path = Path(path)
    data = load_yaml(path, GeometryError, "footprint file")
    if not isinstance(data, dict) or not isinstance(data.get("footprints"), dict) or not data["footprints"]:
        raise GeometryError("%s: missing field 'footprints' (a mapping of name -> polygon)" % path)
    out = {}
    for name, verts in data["footprints"].items():
        out[name] = Footprint(str(name), validate_polygon(verts, "%s: footprints.%s" % (path, name)))
    return out


def footprints_from_mapping(mapping: Dict[str, Sequence], source: str = "config") -> Dict[str, Footprint]:
    """Validate an in-memory ``{name: vertices}`` mapping into footprints."""
    return {n: Footprint(str(n), validate_polygon(v, "%s: footprints.%s" % (source, n))) for n, v in mapping.items()}


def _point_segment_distances(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N, P, M) distances from points p (N, P, 2) to segments a-b (N, M, 2)."""
    e = (b - a)[:, None, :, :]  # (N, 1, M, 2)
    d = p[:, :, None, :] - a[:, None, :, :]  # (N, P, M, 2)
    len2 = np.maximum(np.sum(e * e, axis=-1), 1e-300)
    t = np.clip(np.sum(d * e, axis=-1) / len2, 0.0, 1.0)
    r = d - t[..., None] * e
    return np.sqrt(np.sum(r * r, axis=-1))


def _inside(p: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """(N, P) even-odd inside test of points (N, P, 2) in polygons (N, M, 2)."""
    a, b = poly[:, None, :, :], np.roll(poly, -1, axis=1)[:, None, :, :]  # (N, 1, M, 2)
    px, py = p[:, :, None, 0], p[:, :, None, 1]  # (N, P, 1)
    straddle = (a[..., 1] > py) != (b[..., 1] > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = a[..., 0] + (py - a[..., 1]) * (b[..., 0] - a[..., 0]) / (b[..., 1] - a[..., 1])
    return np.logical_xor.reduce(straddle & (px < x_cross), axis=-1)


def polygon_distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N,) distances [m] between polygon pairs a[i] (N, K, 2) and b[i] (N, M, 2) in one
    frame; 0 when they touch or overlap. Vectorised over pairs: the MPC's safety check
    and the simulators call it for every stage and obstacle at once.

    Two disjoint polygons are as far apart as the nearest vertex-edge pair; they overlap
    when a vertex of one lies in the other or two edges cross properly.
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    if a.ndim == 2:
        a, b = a[None], b[None]
    if len(a) == 0:
        return np.zeros(0)
    a2, b2 = np.roll(a, -1, axis=1), np.roll(b, -1, axis=1)
    d = np.minimum(_point_segment_distances(a, b, b2).min(axis=(1, 2)), _point_segment_distances(b, a, a2).min(axis=(1, 2)))
    overlap = _inside(a, b).any(axis=1) | _inside(b, a).any(axis=1)

    def orient(p, q, r):  # (N, K, M) sign of the turn p -> q -> r
        return np.sign((q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0]))

    p1, p2 = a[:, :, None, :], a2[:, :, None, :]
    q1, q2 = b[:, None, :, :], b2[:, None, :, :]
    cross = ((orient(p1, p2, q1) * orient(p1, p2, q2) < 0) & (orient(q1, q2, p1) * orient(q1, q2, p2) < 0)).any(axis=(1, 2))
    return np.where(overlap | cross | (d <= BOUNDARY_TOL_M), 0.0, d)


def polygon_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Distance [m] between two simple polygons (K, 2) in one frame; 0 when they overlap."""
    return float(polygon_distances(a[None], b[None])[0])
