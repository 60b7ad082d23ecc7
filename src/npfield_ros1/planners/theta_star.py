"""Any-angle Theta* on the occupancy grid, with the paper's simplified footprint: a circle
whose diameter is the robot width, i.e. the grid inflated by half the width. Like
costmap_2d's inflation layer under navfn, cells closer to an obstacle than a preferred
clearance cost extra per metre, so paths keep to the middle of doorways and away from
corners the 1.0 m long body has to turn around (the shortest path grazes them).

Written by hand (no maintained Python Theta* exists) and compiled with numba: a 512 x 512
grid corner to corner is planned in well under a second (see README).

The circle's path is then checked with the whole footprint and, where the body cannot
drive it, re-planned over (cell, heading) (:mod:`.footprint_path`); when no such path
exists the plan fails saying so.
"""

import heapq
import math
import time
from dataclasses import dataclass, field

import numba
import numpy as np

from npfield_ros1.config import ConfigError, from_dict
from npfield_ros1.maps import GridMap
from npfield_ros1.planners.base import GlobalPlanner, PlanResult
from npfield_ros1.planners.errors import PlannerError
from npfield_ros1.planners.footprint_path import FootprintPath, FootprintPathConfig
from npfield_ros1.potential import occupancy_mask, sdf_cells


@dataclass
class ThetaStarConfig:
    robot_width: float = 0.66  # m, the Husky's width: inflation radius is half of it
    unknown_is_occupied: bool = True  # never plan through unobserved space
    preferred_clearance: float = 0.6  # m, about half the footprint's diagonal: room to turn the body
    # Extra cost per metre at the inflation edge (1 = doubles the length there), falling
    # quadratically to 0 at preferred_clearance; 0 gives the plain shortest path.
    clearance_weight: float = 2.0
    # The path checked with the whole footprint (turns in place at its vertices included)
    # and re-planned over (cell, heading) where the body cannot drive it.
    footprint_path: FootprintPathConfig = field(default_factory=FootprintPathConfig)

    def __post_init__(self):
        if not self.robot_width >= 0:
            raise ConfigError("theta_star.robot_width must be >= 0")
        if not self.clearance_weight >= 0 or not self.preferred_clearance >= 0:
            raise ConfigError("theta_star.clearance_weight and preferred_clearance must be >= 0")


@numba.njit(cache=True)
def _los_cost(blocked, cost, r0, c0, r1, c1):
    """Cost of the straight segment between cell centres: its length [cells] times one
    plus the mean cell cost along it, sampled at a quarter cell; -1 when it crosses a
    blocked cell. Grazing a blocked corner can slip through; the inflation band (half the
    robot width) is the margin that absorbs it."""
    n = max(abs(r1 - r0), abs(c1 - c0)) * 4 + 1
    acc = 0.0
    for i in range(n + 1):
        t = i / n
        ri = int(math.floor(r0 + (r1 - r0) * t + 0.5))
        ci = int(math.floor(c0 + (c1 - c0) * t + 0.5))
        if blocked[ri, ci]:
            return -1.0
        acc += cost[ri, ci]
    return math.hypot(r1 - r0, c1 - c0) * (1.0 + acc / (n + 1))


@numba.njit(cache=True)
def _theta_star(blocked, cost, sr, sc, gr, gc):
    h, w = blocked.shape
    n = h * w
    g = np.full(n, np.inf)
    parent = np.full(n, -1, np.int64)
    closed = np.zeros(n, np.bool_)
    start, goal = sr * w + sc, gr * w + gc
    g[start] = 0.0
    parent[start] = start
    heap = [(math.hypot(gr - sr, gc - sc), start)]

    expansions = 0
    drs = np.array([-1, -1, -1, 0, 0, 1, 1, 1])
    dcs = np.array([-1, 0, 1, -1, 1, -1, 0, 1])
    while len(heap) > 0:
        _, s = heapq.heappop(heap)
        if closed[s]:
            continue
        closed[s] = True
        expansions += 1
        if s == goal:
            break
        r, c = s // w, s % w
        p = parent[s]
        pr, pc = p // w, p % w
        for k in range(8):
            nr, nc = r + drs[k], c + dcs[k]
            if nr < 0 or nr >= h or nc < 0 or nc >= w:
                continue
            t = nr * w + nc
            if blocked[nr, nc] or closed[t]:
                continue
            if drs[k] != 0 and dcs[k] != 0 and (blocked[r, nc] or blocked[nr, c]):
                continue  # no corner cutting
            # Theta*'s two candidates, compared by cost (with costs, the parent's line of
            # sight is not always the cheaper one); ties go to the parent (fewer vertices).
            cand, par = g[s] + _los_cost(blocked, cost, r, c, nr, nc), s
            if p != s:
                c_los = _los_cost(blocked, cost, pr, pc, nr, nc)
                if c_los >= 0.0 and g[p] + c_los <= cand + 1e-9:
                    cand, par = g[p] + c_los, p
            if cand < g[t]:
                g[t] = cand
                parent[t] = par
                heapq.heappush(heap, (cand + math.hypot(gr - nr, gc - nc), t))
    if not closed[goal]:
        return np.zeros((0, 2), np.int64), expansions, np.inf
    cells = []
    s = goal
    while s != start:
        cells.append(s)
        s = parent[s]
    cells.append(start)
    out = np.empty((len(cells), 2), np.int64)
    for i in range(len(cells)):
        out[len(cells) - 1 - i, 0] = cells[i] // w
        out[len(cells) - 1 - i, 1] = cells[i] % w
    return out, expansions, g[goal]


class ThetaStarPlanner(GlobalPlanner):
    def __init__(self, cfg: ThetaStarConfig = ThetaStarConfig()):
        self.cfg = cfg
        self.footprint = FootprintPath(cfg.footprint_path, cfg.unknown_is_occupied)

    @classmethod
    def from_config(cls, config, **_):
        return cls(config if isinstance(config, ThetaStarConfig) else from_dict(ThetaStarConfig, config, "theta_star"))

    def _clearance_m(self, grid: GridMap, occ=None) -> np.ndarray:
        """(H, W) distance [m] to the nearest occupied cell's border."""
        if occ is None:
            occ = occupancy_mask(grid.data, self.cfg.unknown_is_occupied)
        # Beyond the map's edge is unobserved too.
        return sdf_cells(occ, edge_occupied=self.cfg.unknown_is_occupied) * grid.resolution

    def inflated(self, grid: GridMap, occ=None, clearance_m=None) -> np.ndarray:
        """(H, W) bool: cells where the robot's circle would touch an obstacle."""
        if clearance_m is None:
            clearance_m = self._clearance_m(grid, occ)
        return clearance_m < 0.5 * self.cfg.robot_width

    def clearance_cost(self, clearance_m: np.ndarray) -> np.ndarray:
        """(H, W) extra cost per metre: clearance_weight at the inflation edge, falling
        quadratically to 0 at preferred_clearance."""
        r0 = 0.5 * self.cfg.robot_width
        r1 = max(self.cfg.preferred_clearance, r0 + 1e-6)
        return self.cfg.clearance_weight * np.clip((r1 - clearance_m) / (r1 - r0), 0.0, 1.0) ** 2

    def _cell(self, grid: GridMap, p, what):
        x, y = float(p[0]), float(p[1])
        if not (math.isfinite(x) and math.isfinite(y)):
            raise PlannerError("theta_star: %s is not finite" % what)
        c = int(math.floor((x - grid.origin[0]) / grid.resolution))
        r = int(math.floor((y - grid.origin[1]) / grid.resolution))
        if not (0 <= r < grid.shape[0] and 0 <= c < grid.shape[1]):
            return None
        return r, c

    def make_plan(self, grid: GridMap, start, goal) -> PlanResult:
        t0 = time.perf_counter()
        s, g = self._cell(grid, start, "start"), self._cell(grid, goal, "goal")
        if s is None or g is None:
            return PlanResult(False, message="%s lies outside the map" % ("start" if s is None else "goal"))
        occ = occupancy_mask(grid.data, self.cfg.unknown_is_occupied)
        clearance_m = self._clearance_m(grid, occ)
        blocked = self.inflated(grid, clearance_m=clearance_m)
        if occ[g]:
            return PlanResult(False, message="goal lies in an obstacle")
        if blocked[g]:
            return PlanResult(False, message="goal is closer than half the robot width to an obstacle")
        if occ[s]:
            return PlanResult(False, message="start lies in an obstacle")
        blocked = blocked.copy()
        blocked[s] = False  # a robot already inside the inflation band may still drive out of it
        cells, expansions, cost = _theta_star(blocked, self.clearance_cost(clearance_m), s[0], s[1], g[0], g[1])
        if len(cells) == 0:
            return PlanResult(False, message="no path: goal unreachable (enclosed or blocked)", expansions=int(expansions))
        res = grid.resolution
        path = np.column_stack([grid.origin[0] + (cells[:, 1] + 0.5) * res, grid.origin[1] + (cells[:, 0] + 0.5) * res])
        path[0] = (float(start[0]), float(start[1]))
        path[-1] = (float(goal[0]), float(goal[1]))
        note = ""
        if self.cfg.footprint_path.enabled:
            start_yaw = float(start[2]) if len(start) > 2 and math.isfinite(float(start[2])) else None
            fgrid = self.footprint.checked_grid(grid)
            bad = self.footprint.check(fgrid, path, start_yaw)
            if bad is not None:
                # The circle's path asks for a turn or a slant the body cannot make: plan
                # over (cell, heading) with the same clearance cost.
                fpath, exp2, capped = self.footprint.replan(fgrid, self.clearance_cost(clearance_m),
                                                            (float(start[0]), float(start[1])), start_yaw,
                                                            (float(goal[0]), float(goal[1])))
                expansions += exp2
                if fpath is None:
                    why = ("search stopped after %d expansions" % exp2 if capped else
                           "every route is narrower than the %.2f x %.2f m footprint can drive or turn in"
                           % tuple(np.ptp(np.asarray(self.cfg.footprint_path.footprint), axis=0)))
                    return PlanResult(False, message="no footprint-feasible path: %s (the circle's path touches "
                                      "at segment %d)" % (why, bad), expansions=int(expansions))
                path = fpath
                note = ", footprint re-plan (segment %d touched)" % bad
        length = float(np.hypot(*np.diff(path, axis=0).T).sum()) if len(path) > 1 else 0.0
        return PlanResult(True, path, length, "ok in %.3f s%s" % (time.perf_counter() - t0, note), int(expansions))
