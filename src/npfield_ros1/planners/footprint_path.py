"""The global path checked, and where needed re-planned, for the whole footprint.

Theta* plans for a circle of the robot's width; a 1.0 m long body cannot make every turn
that circle can (turning in a doorway, or crossing one at a slant). This module checks a
path with the exact footprint (``potential.FootprintChecker``, the simulator's contact
rule, with the local planners' wall margin): every segment at its own heading, and the
in-place rotation at each vertex (from the robot's heading at the start) swept in small
angle steps. Where the check fails, a heading-aware search finds a path the body can
drive: A* over (cell, heading) with 16 headings (the directions of the 16-cell
neighbourhood), moves forward along the heading (the base does not plan in reverse) and
turns in place, each checked against a configuration space per heading (the occupancy
dilated with the rotated footprint, and with its sweep to the next heading, by OpenCV),
with the same clearance cost as Theta*. Its path is then pulled taut (any-angle shortcuts
that pass the exact check) so the local planners get few, long segments. The search's
poses are cell centres, so where it finds nothing on the map's cells it searches again on
finer ones (``refine``). When no (cell, heading) path exists, the planner says so instead
of handing the local planner a route the body cannot drive.

The search itself is in :mod:`.heading_lattice`.
"""

import math
from dataclasses import dataclass, field
from typing import List

import numpy as np

from npfield_ros1.config import ConfigError
from npfield_ros1.geometry import GeometryError
from npfield_ros1.geometry.path import wrap_angle
from npfield_ros1.geometry.polygon import validate_polygon
from npfield_ros1.maps import GridMap
from npfield_ros1.planners.heading_lattice import HEADINGS, MOVES, TURNS, cspace_kernels, dilate, lattice
from npfield_ros1.potential import FootprintChecker
_KERNELS = {}  # (footprint, margin, turn step, resolution) -> (exact, sweep) kernels; a few per process


@dataclass
class FootprintPathConfig:
    enabled: bool = True  # False: Theta*'s circle path as it is
    footprint: List[List[float]] = field(default_factory=lambda: [[-0.5, -0.33], [0.5, -0.33], [0.5, 0.33], [-0.5, 0.33]])
    margin: float = 0.03  # m kept from cell squares: the MPC's wall_margin, so its check accepts what this passes
    check_step: float = 0.05  # m between checked poses along a segment (half a cell)
    turn_step: float = 0.05  # rad between checked headings of an in-place turn (3 degrees: 3 cm at a 0.6 m corner)
    turn_cost: float = 0.3  # m of path a 1 rad turn costs (times 1 + the clearance cost there): turns go where there is room
    max_expansions: int = 5000000  # bound on the search's work (a 512 x 512 map has 4.2 M states)
    refine: int = 2  # when no path is found on the map's cells, search again on cells this many times finer: an 0.8 m door centred on a cell edge leaves the 0.72 m body-with-margin no cell-centred pose at 0.1 m

    def __post_init__(self):
        try:
            validate_polygon(self.footprint, "footprint_path.footprint")
        except GeometryError as exc:
            raise ConfigError(str(exc)) from None
        if not self.margin >= 0 or not self.turn_cost >= 0:
            raise ConfigError("footprint_path.margin and turn_cost must be >= 0")
        if not self.check_step > 0 or not self.turn_step > 0 or self.max_expansions < 1:
            raise ConfigError("footprint_path.check_step, turn_step and max_expansions must be > 0")
        if not 1 <= self.refine <= 4:
            raise ConfigError("footprint_path.refine must be 1 (off) to 4, got %r" % (self.refine,))


class FootprintPath:
    """``check(grid, path, start_yaw)`` and ``search(grid, start, goal, cost)`` for one
    footprint; the configuration-space kernels are made once per footprint and map
    resolution."""

    def __init__(self, cfg: FootprintPathConfig, unknown_is_occupied: bool = True):
        self.cfg = cfg
        self.checker = FootprintChecker(np.asarray(cfg.footprint, dtype=np.float64))
        self.unknown_is_occupied = unknown_is_occupied

    def checked_grid(self, grid: GridMap) -> GridMap:
        """The grid the footprint is checked on: as it is, or, where unknown space is free,
        unknown cells freed and the map padded with free cells (the checker counts the
        outside as occupied)."""
        if self.unknown_is_occupied:
            return grid
        pad = int(math.ceil((self.checker.radius + self.cfg.margin) / grid.resolution)) + 2
        data = np.pad(np.where(grid.data < 0, 0, grid.data).astype(np.int8), pad)
        return GridMap(data, grid.resolution, (grid.origin[0] - pad * grid.resolution, grid.origin[1] - pad * grid.resolution))

    # -- the exact check -----------------------------------------------------------------------
    def _segment_poses(self, a, b):
        d = np.asarray(b, float) - np.asarray(a, float)
        length = float(np.hypot(*d))
        n = max(1, int(math.ceil(length / self.cfg.check_step)))
        t = np.linspace(0.0, 1.0, n + 1)
        return np.column_stack([a[0] + t * d[0], a[1] + t * d[1], np.full(n + 1, math.atan2(d[1], d[0]))])

    def _turn_poses(self, p, h0, h1):
        d = float(wrap_angle(h1 - h0))
        n = max(1, int(math.ceil(abs(d) / self.cfg.turn_step)))
        return np.column_stack([np.full(n + 1, p[0]), np.full(n + 1, p[1]), h0 + np.linspace(0.0, d, n + 1)])

    def _clear(self, grid, poses) -> bool:
        return bool(self.checker.clear(grid, poses, self.cfg.margin).all())

    def _segment_ok(self, grid, a, b, h_in=None, h_next=None, from_start=False) -> bool:
        """The turn at ``a`` from h_in onto a->b, the segment, and the turn at ``b`` onto
        h_next. ``from_start``: ``a`` is the robot's pose; if that already touches (the robot
        is there), only where the segment goes counts."""
        seg = self._segment_poses(a, b)
        poses = [seg]
        if h_in is not None:
            poses.append(self._turn_poses(a, h_in, seg[0, 2]))
        if from_start and not self._clear(grid, np.array([[a[0], a[1], seg[0, 2] if h_in is None else h_in]])):
            poses = [seg[1:]]
        if h_next is not None:
            poses.append(self._turn_poses(b, seg[0, 2], h_next))
        return self._clear(grid, np.vstack(poses))

    def check(self, grid: GridMap, path, start_yaw=None):
        """None when the footprint can drive ``path`` (turning in place at its vertices,
        from ``start_yaw`` at the start when given), else the index of the first segment
        (with the turn onto it) that touches."""
        path = np.asarray(path, dtype=np.float64)
        h, first = start_yaw, True
        for i in range(len(path) - 1):
            a, b = path[i], path[i + 1]
            if np.hypot(*(b - a)) < 1e-9:
                continue
            if not self._segment_ok(grid, a, b, h, from_start=first):
                return i
            h, first = math.atan2(b[1] - a[1], b[0] - a[0]), False
        return None

    # -- the heading-aware search --------------------------------------------------------------
    def _cspace(self, grid: GridMap, occ: np.ndarray):
        """(16, H, W) footprint at each heading, (16, H, W) turn from heading k to k + 1."""
        res = round(float(grid.resolution), 9)
        key = (tuple(map(tuple, self.cfg.footprint)), self.cfg.margin, self.cfg.turn_step, res)
        if key not in _KERNELS:
            sets = [[a] for a in HEADINGS]
            for k, a in enumerate(HEADINGS):
                d = float(wrap_angle(HEADINGS[(k + 1) % len(HEADINGS)] - a))
                sets.append(a + np.linspace(0.0, d, max(2, int(math.ceil(abs(d) / self.cfg.turn_step)) + 1)))
            # One check per set: all of them at once builds (poses x squares) arrays of 15 M.
            ks = [cspace_kernels(self.checker, res, [a], self.cfg.margin)[0] for a in sets]
            if len(_KERNELS) >= 8:
                _KERNELS.clear()
            _KERNELS[key] = (ks[:len(HEADINGS)], ks[len(HEADINGS):])
        exact, sweep = _KERNELS[key]
        return (np.stack([dilate(occ, k) for k in exact]).astype(np.bool_),
                np.stack([dilate(occ, k) for k in sweep]).astype(np.bool_))

    def search(self, grid: GridMap, cost: np.ndarray, start_cell, start_yaw, goal_cell, start_xy=None):
        """On a :meth:`checked_grid` ``grid``, with the clearance ``cost`` and the cells of
        the original map (a padded grid shifts them): (states (M, 3) heading index, row,
        col of ``grid``; expansions; whether max_expansions stopped it); no states: no path.
        ``start_xy``: the robot's position; the cells whose centres surround it start too
        (a robot 5 cm off its cell's centre may fit a gap that centre does not)."""
        pad = (grid.shape[0] - cost.shape[0]) // 2  # checked_grid pads as many cells on every side
        if pad:
            cost = np.pad(cost, pad)
            start_cell = (start_cell[0] + pad, start_cell[1] + pad)
            goal_cell = (goal_cell[0] + pad, goal_cell[1] + pad)
        blocked, sweep = self._cspace(grid, grid.occupied(True))
        sr, sc = start_cell
        starts = [(sr, sc)]
        if start_xy is not None:
            res, (ox, oy) = grid.resolution, grid.origin
            r0 = int(math.floor((start_xy[1] - oy) / res - 0.5))
            c0 = int(math.floor((start_xy[0] - ox) / res - 0.5))
            starts += [(r, c) for r in (r0, r0 + 1) for c in (c0, c0 + 1) if (r, c) != (sr, sc)
                       and 0 <= r < grid.shape[0] and 0 <= c < grid.shape[1]]
        if start_yaw is None:
            sk = -1
        else:
            sk = int(np.argmin(np.abs(wrap_angle(HEADINGS - start_yaw))))
        # The robot is where it is: its own cell does not block it (it may drive out).
        blocked[:, sr, sc] = False
        gr, gc = goal_cell
        states, expansions = lattice(blocked, sweep, cost.astype(np.float64), MOVES, TURNS, self.cfg.turn_cost / grid.resolution,
                             np.array(starts, np.int64), sk, gr, gc, self.cfg.max_expansions)
        return states, int(expansions), expansions >= self.cfg.max_expansions

    def replan(self, grid: GridMap, cost: np.ndarray, start, start_yaw, goal):
        """The footprint's path from ``start`` (x, y) to ``goal`` on a :meth:`checked_grid`
        ``grid`` with the clearance ``cost`` of the original map's cells: the search at the
        map's cells, then, where that finds none, on cells ``refine`` times finer (the
        same squares, split; the search's poses are cell centres, so finer cells let the
        body line up with a gap whose centre lies between two of the map's). Each level
        from ``start_yaw``, then from any heading (the robot's own pose may be the trap:
        too close to a wall end to turn; getting out is the local planner's and the
        recoveries' job). Returns (path (M, 2) or None, expansions, capped)."""
        expansions = 0
        for factor in sorted({1, self.cfg.refine}):
            g, c = _split(grid, cost, factor)
            sc, gc = _cell(g, c, start), _cell(g, c, goal)
            for yaw in ([start_yaw, None] if start_yaw is not None else [None]):
                states, n, capped = self.search(g, c, sc, yaw, gc, start)
                expansions += n
                if capped:
                    return None, expansions, True
                if len(states):
                    return self.taut(g, states, start, goal, yaw), expansions, False
        return None, expansions, False

    def taut(self, grid: GridMap, states, start, goal, start_yaw=None) -> np.ndarray:
        """The lattice path as few segments: from each vertex, the farthest later lattice
        cell reachable by one straight segment that passes the exact check (with the turns
        at both ends); the lattice's next cell when none does."""
        res, (ox, oy) = grid.resolution, grid.origin
        # Cells where the heading changes, the ends, and every 5th cell of a straight run.
        cells, heads = [], []
        for i, (k, r, c) in enumerate(states):
            if cells and cells[-1] == (r, c):
                heads[-1] = HEADINGS[k]  # turned in place: leave with the last heading
                continue
            cells.append((r, c))
            heads.append(HEADINGS[k])
        pts = np.array([[ox + (c + 0.5) * res, oy + (r + 0.5) * res] for r, c in cells])
        pts[0], pts[-1] = start[:2], goal[:2]
        keep = [i for i in range(len(pts)) if i in (0, len(pts) - 1) or heads[i] != heads[i - 1] or i % 5 == 0]
        out = [pts[0]]
        cur, h_in = 0, start_yaw
        while cur < len(pts) - 1:
            best = None
            for j in [i for i in keep if i > cur]:
                h_next = heads[j] if j < len(pts) - 1 else None
                if self._segment_ok(grid, pts[cur], pts[j], h_in, h_next, from_start=cur == 0):
                    best = j
                elif best is not None:
                    break
            if best is None:
                best = cur + 1  # the lattice's own move (checked on the configuration space)
            d = pts[best] - pts[cur]
            h_in = math.atan2(d[1], d[0]) if np.hypot(*d) > 1e-9 else h_in
            out.append(pts[best])
            cur = best
        return np.array(out)


def _cell(grid: GridMap, cost: np.ndarray, xy):
    """(row, col) of ``xy`` among the cells of ``cost`` (the map without a checked_grid's padding)."""
    pad = (grid.shape[0] - cost.shape[0]) // 2
    return (int(math.floor((xy[1] - grid.origin[1]) / grid.resolution)) - pad,
            int(math.floor((xy[0] - grid.origin[0]) / grid.resolution)) - pad)


def _split(grid: GridMap, cost: np.ndarray, factor: int):
    """``grid`` with each cell split into factor x factor cells of the same value (the same
    squares), and ``cost`` likewise; the padding of a :meth:`FootprintPath.checked_grid`
    is kept centred."""
    if factor == 1:
        return grid, cost
    up = np.ones((factor, factor), np.int8)
    data = np.kron(grid.data, up).astype(np.int8)
    return (GridMap(data, grid.resolution / factor, grid.origin, grid.name, grid.meta),
            np.kron(cost, np.ones((factor, factor))))
