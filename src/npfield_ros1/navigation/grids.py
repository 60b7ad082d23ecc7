"""Grid queries the navigator needs: the local costmap laid over the global one, free
space under a footprint or a disc, and what is wrong with a goal cell."""

import math

import numpy as np

from npfield_ros1.geometry import transform_points
from npfield_ros1.maps import GridMap
from npfield_ros1.potential import FootprintChecker


def overlay(base: GridMap, top: GridMap, top_pose=(0.0, 0.0, 0.0)) -> GridMap:
    """``base`` with the known cells of ``top`` written over it.

    ``top_pose``: the pose of ``top``'s frame in ``base``'s (the local costmap lives in
    ``odom``, the global one in ``map``; map -> odom is a small rotation in general).
    Each base cell inside ``top`` takes the value of the top cell under its centre;
    unknown top cells keep the base value (the local window has not seen them, the map has).
    """
    out = base.data.copy()
    res = base.resolution
    x, y, th = (float(v) for v in top_pose)
    # Bounds of top in base's frame, to visit only base cells it can cover.
    th_, tw = top.shape
    corners = np.array([[0, 0], [tw, 0], [tw, th_], [0, th_]], dtype=np.float64) * top.resolution + np.asarray(top.origin)
    c = transform_points(corners, (x, y, th))
    lo = np.floor((c.min(0) - np.asarray(base.origin)) / res).astype(int)
    hi = np.ceil((c.max(0) - np.asarray(base.origin)) / res).astype(int)
    c0, r0 = np.maximum(lo, 0)
    c1, r1 = min(hi[0], base.shape[1]), min(hi[1], base.shape[0])
    if c0 >= c1 or r0 >= r1:
        return GridMap(out, res, base.origin, base.name)
    rr, cc = np.mgrid[r0:r1, c0:c1]
    px = base.origin[0] + (cc + 0.5) * res - x
    py = base.origin[1] + (rr + 0.5) * res - y
    cs, sn = math.cos(th), math.sin(th)
    # Base cell centres in top's frame (inverse rotation), then top's cell indices.
    tx, ty = cs * px + sn * py, -sn * px + cs * py
    tc = np.floor((tx - top.origin[0]) / top.resolution).astype(int)
    tr = np.floor((ty - top.origin[1]) / top.resolution).astype(int)
    inside = (tc >= 0) & (tc < tw) & (tr >= 0) & (tr < th_)
    vals = np.full(rr.shape, -1, dtype=np.int8)
    vals[inside] = top.data[tr[inside], tc[inside]]
    known = vals >= 0
    window = out[r0:r1, c0:c1]
    window[known] = vals[known]
    return GridMap(out, res, base.origin, base.name)


def _inside_map(grid: GridMap, points) -> bool:
    p = np.asarray(points, dtype=np.float64)
    h, w = grid.shape
    lo = np.asarray(grid.origin)
    hi = lo + np.array([w, h]) * grid.resolution
    return bool(np.all((p >= lo) & (p <= hi)))


def footprint_free(grid: GridMap, footprint, pose) -> bool:
    """The footprint (base_link polygon) at ``pose`` overlaps no occupied or unknown cell's
    square and stays inside the map (outside it is not known to be free): the simulator's
    contact rule, so a recovery cannot push a body corner into a cell a centre test misses."""
    poly = transform_points(np.asarray(footprint, dtype=np.float64), pose)
    if not _inside_map(grid, poly):
        return False
    return bool(FootprintChecker(footprint).clear(grid, [pose])[0])


def disc_free(grid: GridMap, centre, radius: float) -> bool:
    """No occupied or unknown cell's square within ``radius`` of ``centre``: the disc a
    footprint sweeps turning in place about it."""
    cx, cy = float(centre[0]), float(centre[1])
    box = np.array([[cx - radius, cy - radius], [cx + radius, cy + radius]])
    if not _inside_map(grid, box):
        return False
    res = grid.resolution
    c0, r0 = np.floor((box[0] - np.asarray(grid.origin)) / res).astype(int) - 1
    c1, r1 = np.ceil((box[1] - np.asarray(grid.origin)) / res).astype(int) + 1
    rr, cc = np.mgrid[max(r0, 0):min(r1, grid.shape[0]), max(c0, 0):min(c1, grid.shape[1])]
    # Distance from the centre to each cell's square (0 inside it).
    dx = np.maximum(np.abs(grid.origin[0] + (cc + 0.5) * res - cx) - 0.5 * res, 0.0)
    dy = np.maximum(np.abs(grid.origin[1] + (rr + 0.5) * res - cy) - 0.5 * res, 0.0)
    touching = dx * dx + dy * dy <= radius * radius
    occ = grid.occupied(unknown_is_occupied=True)
    return not bool(np.any(occ[rr[touching], cc[touching]]))


def with_people(grid: GridMap, people) -> GridMap:
    """The grid with each of ``people`` (MovingObstacles, taken where they stand) marked
    occupied on every cell whose square may touch its box: what a recovery behaviour checks
    its rotation or back-up against, since the costmaps do not mark tracked people."""
    if not people:
        return grid
    data = grid.data.copy()
    res = grid.resolution
    h, w = data.shape
    for o in people:
        r = math.hypot(o.length, o.width) / 2 + res
        c0, r0 = np.floor((np.array([o.x - r, o.y - r]) - np.asarray(grid.origin)) / res).astype(int)
        c1, r1 = np.ceil((np.array([o.x + r, o.y + r]) - np.asarray(grid.origin)) / res).astype(int)
        rr, cc = np.mgrid[max(r0, 0):min(r1, h), max(c0, 0):min(c1, w)]
        px, py = grid.origin[0] + (cc + 0.5) * res - o.x, grid.origin[1] + (rr + 0.5) * res - o.y
        ct, st = math.cos(o.theta), math.sin(o.theta)
        # A square touching the box has its centre within the box grown by half its diagonal.
        grow = res / math.sqrt(2.0)
        inside = (np.abs(ct * px + st * py) <= o.length / 2 + grow) & (np.abs(-st * px + ct * py) <= o.width / 2 + grow)
        data[rr[inside], cc[inside]] = 100
    return GridMap(data, res, grid.origin, grid.name, dict(grid.meta))


def goal_problem(grid: GridMap, goal) -> str:
    """Why no plan can end at ``goal`` (x, y) in ``grid``, or "" when its cell is free."""
    gx, gy = float(goal[0]), float(goal[1])
    c = int(math.floor((gx - grid.origin[0]) / grid.resolution))
    r = int(math.floor((gy - grid.origin[1]) / grid.resolution))
    if not (0 <= r < grid.shape[0] and 0 <= c < grid.shape[1]):
        return "goal (%.2f, %.2f) lies outside the global costmap" % (gx, gy)
    v = int(grid.data[r, c])
    if v >= 50:
        return "goal (%.2f, %.2f) lies in an occupied cell of the global costmap" % (gx, gy)
    if v < 0:
        return "goal (%.2f, %.2f) lies in unknown space of the global costmap" % (gx, gy)
    return ""
