"""``obstacle``: costmap_2d's ObstacleLayer. Observation sources mark their points lethal
(within ``obstacle_range``) and clear the cells their rays cross (within
``raytrace_range``, the end cell included, marking after clearing), on a grid of the
layer's own that is combined into the master (maximum by default).

Sources: ``LaserScan`` as costmap_2d reads it (with ``inf_is_valid`` a +inf beam clears up
to ``range_max``; without it non-finite and out-of-range beams are dropped), and
``OccupancyGrid`` (the package's addition, for RTAB-Map's local grid
``/rtabmap_local/grid_map``): occupied cells (>= 50) mark, free cells within
``raytrace_range`` clear, unknown cells leave the layer as it is.

All rays of a scan are traced in one OpenCV ``polylines`` call (4-connected lines through
the rays' exact end points, clipped at the grid's edge), not a Python loop per beam; a
4-connected line leaves no cell a ray cuts diagonally, so a wall that is gone is cleared.
"""

import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional

import cv2
import numpy as np

from npfield_ros1.config import ConfigError, from_dict
from npfield_ros1.costmap.costs import FREE_SPACE, LETHAL_OBSTACLE, NO_INFORMATION
from npfield_ros1.costmap.errors import CostmapError
from npfield_ros1.costmap.grid import CostGrid
from npfield_ros1.costmap.layers.base import Layer, grow
from npfield_ros1.geometry import points_in_polygon, transform_points
from npfield_ros1.maps import GridMap

DATA_TYPES = ("LaserScan", "OccupancyGrid")
SHIFT = 8  # fractional bits of the ray end points given to OpenCV
# An observation this much older than the newest kept means the clock went back (a rosbag
# loop, a restarted simulator): the buffer starts over from it instead of keeping the
# pre-jump observations and dropping every new one as too old.
CLOCK_RESET = 2.0  # s
# Observations kept per source at most: stamps that do not advance (a driver stamping 0)
# must not grow the buffer under a persistence window.
MAX_KEPT = 100


@dataclass
class ObservationSourceConfig:
    topic: str = ""  # default: the source's name
    sensor_frame: str = ""  # empty: the message's frame
    data_type: str = "LaserScan"
    marking: bool = True
    clearing: bool = False
    observation_persistence: float = 0.0  # s observations are kept (0: only the newest)
    expected_update_rate: float = 0.0  # s between observations before the source is stale (0: never)
    obstacle_range: Optional[float] = None  # m; None: the layer's / costmap's
    raytrace_range: Optional[float] = None  # m
    min_obstacle_height: float = 0.0  # m of the sensor's points in the global frame
    max_obstacle_height: float = 2.0
    inf_is_valid: bool = False

    def __post_init__(self):
        if self.data_type not in DATA_TYPES:
            raise ConfigError("observation source data_type %r not one of %s" % (self.data_type, ", ".join(DATA_TYPES)))
        if self.observation_persistence < 0 or self.expected_update_rate < 0:
            raise ConfigError("observation_persistence and expected_update_rate must be >= 0")


@dataclass
class ObstacleLayerConfig:
    enabled: bool = True
    observation_sources: str = ""  # space-separated source names, each a section of this layer
    sources: Dict[str, ObservationSourceConfig] = field(default_factory=dict)
    obstacle_range: float = 2.5  # m, costmap_2d's default (Husky 5.5)
    raytrace_range: float = 3.0  # m, costmap_2d's default (Husky 6.0)
    max_obstacle_height: float = 2.0  # m
    track_unknown_space: Optional[bool] = None  # None: the costmap's
    footprint_clearing_enabled: bool = True  # the robot's own footprint is free
    combination_method: int = 1  # 0 overwrite, 1 maximum, 99 nothing

    def __post_init__(self):
        if self.combination_method not in (0, 1, 99):
            raise ConfigError("obstacle.combination_method must be 0, 1 or 99")
        for name in ("obstacle_range", "raytrace_range"):
            if not getattr(self, name) >= 0:
                raise ConfigError("obstacle.%s must be >= 0" % name)

    @classmethod
    def from_mapping(cls, d: dict, where: str, inherited: dict) -> "ObstacleLayerConfig":
        """costmap_2d's layout: ``observation_sources`` names sections of the layer; ranges
        missing from a section come from the layer, then from the costmap (searchParam)."""
        d = dict(d or {})
        names = str(d.get("observation_sources", "")).split()
        sources = {}
        for n in names:
            sec = d.pop(n, None)
            if not isinstance(sec, dict):
                raise ConfigError("%s: observation source %r has no section" % (where, n))
            sec = dict(sec)
            for k in ("obstacle_range", "raytrace_range"):
                sec.setdefault(k, d.get(k, inherited.get(k)))
            sec.setdefault("topic", n)
            sources[n] = from_dict(ObservationSourceConfig, sec, "%s.%s" % (where, n))
        for k in ("obstacle_range", "raytrace_range"):
            if k not in d and inherited.get(k) is not None:
                d[k] = inherited[k]
        cfg = from_dict(cls, d, where)
        cfg.sources = sources
        for s in sources.values():
            s.obstacle_range = cfg.obstacle_range if s.obstacle_range is None else s.obstacle_range
            s.raytrace_range = cfg.raytrace_range if s.raytrace_range is None else s.raytrace_range
        return cfg


@dataclass
class Observation:
    stamp: float
    origin: np.ndarray  # (2,) sensor position, global frame
    marks: np.ndarray  # (N, 2) points to mark, global frame
    clears: np.ndarray  # (M, 2) ray ends to clear to (LaserScan) ...
    free_cells: Optional[np.ndarray] = None  # ... or (K, 2) free cell centres (OccupancyGrid)
    z: float = 0.0


class ObstacleLayer(Layer):
    def __init__(self, name, cfg: ObstacleLayerConfig, costmap):
        super().__init__(name, cfg, costmap)
        tu = costmap.cfg.track_unknown_space if cfg.track_unknown_space is None else cfg.track_unknown_space
        self.grid = CostGrid(1, 1, costmap.master.resolution, costmap.master.origin,
                             NO_INFORMATION if tu else FREE_SPACE)
        self.grid.match(costmap.master)
        self.buffers: Dict[str, List[Observation]] = {n: [] for n in cfg.sources}
        self.last_seen: Dict[str, float] = {}
        self.owner = None  # callable (N, 2) points -> (N,) bool: cells owned by the dynamic layer

    def match_size(self, master):
        self.grid.match(master)

    def source(self, name: str) -> ObservationSourceConfig:
        if name not in self.cfg.sources:
            raise CostmapError("%s: no observation source %r (sources: %s)" % (self.name, name, " ".join(self.cfg.sources)))
        return self.cfg.sources[name]

    def _keep(self, name, obs: Observation):
        src = self.cfg.sources[name]
        buf = self.buffers[name]
        if buf and obs.stamp < max(o.stamp for o in buf) - CLOCK_RESET:
            buf.clear()
        buf.append(obs)
        newest = max(o.stamp for o in buf)
        if src.observation_persistence == 0:
            buf[:] = [o for o in buf if o.stamp == newest][-1:]
        else:
            buf[:] = [o for o in buf if newest - o.stamp <= src.observation_persistence][-MAX_KEPT:]
        self.last_seen[name] = newest

    def add_scan(self, name: str, stamp: float, sensor_pose, angles, ranges, range_min: float, range_max: float,
                 sensor_z: float = 0.0) -> None:
        """A LaserScan: beam angles in the sensor frame, the sensor's pose in the global frame."""
        src = self.source(name)
        if src.data_type != "LaserScan":
            raise CostmapError("%s.%s: a LaserScan for a %s source" % (self.name, name, src.data_type))
        r = np.asarray(ranges, dtype=np.float64).copy()
        a = np.asarray(angles, dtype=np.float64)
        if r.shape != a.shape:
            raise CostmapError("%s.%s: %d ranges for %d angles" % (self.name, name, r.size, a.size))
        if src.inf_is_valid:
            r[np.isposinf(r)] = range_max - 1e-4
        ok = np.isfinite(r) & (r >= range_min) & (r < range_max)
        x, y, th = (float(v) for v in sensor_pose)
        ang = a[ok] + th
        pts = np.column_stack([x + r[ok] * np.cos(ang), y + r[ok] * np.sin(ang)])
        self._keep(name, Observation(float(stamp), np.array([x, y]), pts, pts, None, float(sensor_z)))

    def add_grid(self, name: str, stamp: float, grid: GridMap, pose=(0.0, 0.0, 0.0), sensor_xy=None) -> None:
        """An OccupancyGrid observation; ``pose``: its frame in the global frame; the
        sensor (ray origin for the range limits) defaults to the grid's centre."""
        src = self.source(name)
        if src.data_type != "OccupancyGrid":
            raise CostmapError("%s.%s: an OccupancyGrid for a %s source" % (self.name, name, src.data_type))
        h, w = grid.shape
        xs = grid.origin[0] + (np.arange(w) + 0.5) * grid.resolution
        ys = grid.origin[1] + (np.arange(h) + 0.5) * grid.resolution
        gx, gy = np.meshgrid(xs, ys)
        occ = grid.data >= 50
        free = (grid.data >= 0) & (grid.data < 50)
        marks = transform_points(np.column_stack([gx[occ], gy[occ]]), pose)
        frees = transform_points(np.column_stack([gx[free], gy[free]]), pose)
        centre = transform_points(np.array([[xs.mean(), ys.mean()]]), pose)[0] if sensor_xy is None else sensor_xy
        self._keep(name, Observation(float(stamp), np.asarray(centre, float), marks, np.zeros((0, 2)), frees))

    def update_bounds(self, robot_pose, bounds):
        g = self.grid
        for name, buf in self.buffers.items():
            src = self.cfg.sources[name]
            if not src.clearing:
                continue
            for o in buf:
                self._clear(o, src, bounds)
        for name, buf in self.buffers.items():
            src = self.cfg.sources[name]
            if not src.marking:
                continue
            for o in buf:
                if not (src.min_obstacle_height <= o.z <= min(src.max_obstacle_height, self.cfg.max_obstacle_height)):
                    continue
                p = o.marks
                if len(p) == 0:
                    continue
                p = p[np.hypot(*(p - o.origin).T) < src.obstacle_range]
                if self.owner is not None and len(p):
                    p = p[~self.owner(p)]
                rc = g.world_to_cell(p)
                rc = rc[g.inside(rc)]
                g.costs[rc[:, 0], rc[:, 1]] = LETHAL_OBSTACLE
                if len(p):
                    grow(bounds, *p.min(0), *(p.max(0)))
        if self.owner is not None:
            self._clear_owned(bounds)
        if self.cfg.footprint_clearing_enabled:
            fp = transform_points(self.costmap.footprint, robot_pose)
            self._fill_polygon(fp, FREE_SPACE)
            grow(bounds, *fp.min(0), *fp.max(0))

    def _clear(self, o: Observation, src, bounds):
        g = self.grid
        if o.free_cells is not None:  # a grid observation: its free cells near the sensor
            f = o.free_cells[np.hypot(*(o.free_cells - o.origin).T) <= src.raytrace_range]
            rc = g.world_to_cell(f)
            rc = rc[g.inside(rc)]
            g.costs[rc[:, 0], rc[:, 1]] = FREE_SPACE
            if len(f):
                grow(bounds, *f.min(0), *f.max(0))
            return
        o_rc = g.world_to_cell(o.origin[None])
        if not g.inside(o_rc)[0] or len(o.clears) == 0:
            return  # costmap_2d skips a sensor outside the map
        d = o.clears - o.origin
        n = np.hypot(*d.T)
        scale = np.minimum(1.0, src.raytrace_range / np.maximum(n, 1e-12))
        ends = o.origin + d * scale[:, None]
        # Pixel coordinates with OpenCV's centre convention (pixel i spans [i - 0.5, i + 0.5)),
        # in fixed point (SHIFT fractional bits) so each line is the continuous ray.
        c0 = (o.origin - g.origin) / g.resolution - 0.5
        c1 = (ends - g.origin) / g.resolution - 0.5
        lines = np.stack([np.broadcast_to(c0, c1.shape), c1], axis=1)  # (B, 2, 2) in (col, row)
        mask = np.zeros(g.shape, np.uint8)
        cv2.polylines(mask, list(np.round(lines * (1 << SHIFT)).astype(np.int32)), False, 1, lineType=cv2.LINE_4,
                      shift=SHIFT)
        g.costs[mask.astype(bool)] = FREE_SPACE
        grow(bounds, *np.minimum(ends.min(0), o.origin), *np.maximum(ends.max(0), o.origin))

    def _fill_polygon(self, poly, value):
        g = self.grid
        cells = np.round((np.asarray(poly) - g.origin) / g.resolution - 0.5).astype(np.int32)  # (col, row) of centres
        cv2.fillConvexPoly(g.costs, cells, int(value))

    def _clear_owned(self, bounds):
        """Cells the dynamic layer owns carry no static marks (a walker leaves no trail)."""
        g = self.grid
        marked = np.argwhere(g.costs == LETHAL_OBSTACLE)
        if len(marked) == 0:
            return
        centres = g.origin + (marked[:, ::-1] + 0.5) * g.resolution
        owned = self.owner(centres)
        if owned.any():
            g.costs[marked[owned, 0], marked[owned, 1]] = FREE_SPACE
            p = centres[owned]
            grow(bounds, *p.min(0), *p.max(0))

    def update_costs(self, master, bounds):
        m = self.cfg.combination_method
        if m == 99:
            return
        layer, old = self.grid.costs, master.costs
        known = layer != NO_INFORMATION
        if m == 0:
            master.costs = np.where(known, layer, old).astype(np.uint8)
        else:
            master.costs = np.where(known & ((old == NO_INFORMATION) | (old < layer)), layer, old).astype(np.uint8)

    def reset(self):
        self.grid.reset()
        for b in self.buffers.values():
            b.clear()

    def stale(self, now):
        out = []
        for name, src in self.cfg.sources.items():
            if src.expected_update_rate > 0:
                seen = self.last_seen.get(name)
                if seen is None or now - seen > src.expected_update_rate:
                    out.append("%s/%s (%s)" % (self.name, name, src.topic))
        return out
