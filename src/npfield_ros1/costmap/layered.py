"""The layered costmap (costmap_2d's LayeredCostmap with Costmap2DROS's parameters): a
master grid, fixed over the static map or a rolling window around the robot, and the
layers resolved by name from ``plugins``, updated in order (bounds, then costs).

Parameters keep costmap_2d's names, defaults and units (width / height in metres), and
a costmap's YAML (Husky's ``costmap_common.yaml`` with its local or global file) loads
as it is: sections of layers a costmap does not use are ignored, as costmap_2d does.
"""

import importlib
import math
from dataclasses import dataclass, field, fields
from typing import List, Optional

import numpy as np

from npfield_ros1.config import ConfigError, from_dict
from npfield_ros1.costmap.costs import (FREE_SPACE, LETHAL_OBSTACLE, NO_INFORMATION, circle_footprint,
                                        footprint_radii, pad_footprint, to_occupancy)
from npfield_ros1.costmap.errors import CostmapError
from npfield_ros1.costmap.grid import CostGrid
from npfield_ros1.costmap.layers.dynamic import DynamicObstacleLayer, DynamicObstacleLayerConfig
from npfield_ros1.costmap.layers.inflation import InflationLayer, InflationLayerConfig
from npfield_ros1.costmap.layers.obstacle import ObstacleLayer, ObstacleLayerConfig
from npfield_ros1.costmap.layers.static import StaticLayer, StaticLayerConfig
from npfield_ros1.geometry import GeometryError, validate_polygon
from npfield_ros1.maps import GridMap, resample
from npfield_ros1.maps.errors import MapError
from npfield_ros1.maps.octomap import HeightBand

# Layer types by name; costmap_2d's type names resolve to the same classes, and
# "package.module:Class" (with a "Class" + "Config" dataclass beside it) loads a user layer.
LAYER_TYPES = {
    "static": (StaticLayer, StaticLayerConfig),
    "obstacle": (ObstacleLayer, ObstacleLayerConfig),
    "dynamic_obstacles": (DynamicObstacleLayer, DynamicObstacleLayerConfig),
    "inflation": (InflationLayer, InflationLayerConfig),
}
ALIASES = {"costmap_2d::StaticLayer": "static", "costmap_2d::ObstacleLayer": "obstacle",
           "costmap_2d::VoxelLayer": "obstacle", "costmap_2d::InflationLayer": "inflation",
           "npfield_ros1::StaticLayer": "static", "npfield_ros1::ObstacleLayer": "obstacle",
           "npfield_ros1::DynamicObstacleLayer": "dynamic_obstacles", "npfield_ros1::InflationLayer": "inflation"}


@dataclass
class CostmapConfig:
    global_frame: str = "map"  # costmap_2d's default
    robot_base_frame: str = "base_link"
    transform_tolerance: float = 0.3  # s a transform may lag (Husky 0.5)
    update_frequency: float = 5.0  # Hz (Husky 4)
    publish_frequency: float = 0.0  # Hz, 0: never publish (Husky 3)
    rolling_window: bool = False  # a window centred on the robot (local costmap)
    width: float = 10.0  # m (a rolling window's size; a static map sets a fixed costmap's)
    height: float = 10.0  # m
    resolution: float = 0.05  # m per cell (Husky's)
    origin_x: float = 0.0  # m, lower-left corner without a static map
    origin_y: float = 0.0
    footprint: list = field(default_factory=list)  # [[x, y], ...] in robot_base_frame; empty: robot_radius
    robot_radius: float = 0.46  # m, used without a footprint
    footprint_padding: float = 0.01  # m added outward to the footprint
    footprint_height_band: list = field(default_factory=list)  # [z_min, z_max] m the footprint spans; an OctoMap static map is projected over it (none: no OctoMap)
    track_unknown_space: bool = False  # the layers' default for unknown cells
    always_send_full_costmap: bool = False  # else costmap_updates carry changed boxes
    obstacle_range: Optional[float] = None  # m; read by obstacle layers without their own (searchParam)
    raytrace_range: Optional[float] = None  # m
    plugins: list = field(default_factory=list)  # [{name, type}] or [{name: type}], in update order

    def __post_init__(self):
        for k in ("transform_tolerance", "update_frequency", "publish_frequency", "footprint_padding"):
            if not (math.isfinite(getattr(self, k)) and getattr(self, k) >= 0):
                raise ConfigError("costmap.%s must be >= 0" % k)
        if not (self.resolution > 0 and self.width > 0 and self.height > 0):
            raise ConfigError("costmap: resolution, width and height must be positive")
        if isinstance(self.footprint, str):  # costmap_2d accepts the string form "[[x, y], ...]"
            import yaml

            self.footprint = yaml.safe_load(self.footprint) or []
        if isinstance(self.footprint_height_band, str):  # a rosparam string, as the footprint's
            import yaml

            self.footprint_height_band = yaml.safe_load(self.footprint_height_band) or []
        if self.footprint_height_band:
            try:
                HeightBand.parse(self.footprint_height_band, "costmap.footprint_height_band")
            except MapError as exc:
                raise ConfigError(str(exc)) from None

    def plugin_list(self):
        out = []
        for p in self.plugins:
            if isinstance(p, dict) and "name" in p and "type" in p:
                out.append((str(p["name"]), str(p["type"])))
            elif isinstance(p, dict) and len(p) == 1:  # Husky's [static: costmap_2d::StaticLayer, ...]
                (n, t), = p.items()
                out.append((str(n), str(t)))
            else:
                raise ConfigError("costmap.plugins: entry %r is neither {name, type} nor {name: type}" % (p,))
        if len(set(n for n, _ in out)) != len(out):
            raise ConfigError("costmap.plugins: layer names must be unique")
        return out


def parse_config(mapping: dict, where: str = "costmap"):
    """(CostmapConfig, {layer name: (type, section)}) from a costmap namespace's mapping."""
    d = dict(mapping or {})
    names = {f.name for f in fields(CostmapConfig)}
    own = {k: v for k, v in d.items() if k in names}
    rest = {k: v for k, v in d.items() if k not in names}
    bad = [k for k, v in rest.items() if not isinstance(v, dict)]
    if bad:
        raise ConfigError("%s: unknown parameters %s" % (where, ", ".join(sorted(bad))))
    cfg = from_dict(CostmapConfig, own, where)
    plugins = cfg.plugin_list() or [("static", "static"), ("obstacles", "obstacle"), ("inflation", "inflation")]
    return cfg, {n: (t, rest.get(n, {})) for n, t in plugins}


def _layer_class(type_name: str, where: str):
    t = ALIASES.get(type_name, type_name)
    if t in LAYER_TYPES:
        return LAYER_TYPES[t]
    if ":" in t and "::" not in t:
        mod, cls = t.split(":", 1)
        try:
            m = importlib.import_module(mod)
            return getattr(m, cls), getattr(m, cls + "Config")
        except (ImportError, AttributeError) as exc:
            raise ConfigError("%s: cannot load layer type %r (%s)" % (where, type_name, exc)) from None
    raise ConfigError("%s: unknown layer type %r (known: %s, or module:Class)"
                      % (where, type_name, ", ".join(sorted(set(LAYER_TYPES) | set(ALIASES)))))


class LayeredCostmap:
    def __init__(self, mapping_or_cfg, layers: Optional[dict] = None, name: str = "costmap"):
        if isinstance(mapping_or_cfg, CostmapConfig):
            self.cfg, sections = mapping_or_cfg, layers or {}
        else:
            self.cfg, sections = parse_config(mapping_or_cfg, name)
        c = self.cfg
        self.name = name
        try:  # the planners' rule: a closed ring (first vertex repeated) is the same polygon
            fp = validate_polygon(c.footprint, "%s.footprint" % name) if len(c.footprint) else circle_footprint(
                c.robot_radius)
        except GeometryError as exc:
            raise ConfigError(str(exc)) from None
        self.footprint = pad_footprint(fp, c.footprint_padding)
        self.inscribed_radius, self.circumscribed_radius = footprint_radii(self.footprint)
        rows, cols = int(c.height / c.resolution), int(c.width / c.resolution)
        self.master = CostGrid(rows, cols, c.resolution, (c.origin_x, c.origin_y),
                               NO_INFORMATION if c.track_unknown_space else FREE_SPACE)
        self.layers = []
        for lname, (ltype, section) in sections.items():
            cls, cfg_cls = _layer_class(ltype, "%s.plugins.%s" % (name, lname))
            where = "%s.%s" % (name, lname)
            if cfg_cls is ObstacleLayerConfig:
                lcfg = ObstacleLayerConfig.from_mapping(section, where, {"obstacle_range": c.obstacle_range,
                                                                         "raytrace_range": c.raytrace_range})
            else:
                lcfg = from_dict(cfg_cls, section or {}, where)
            self.layers.append(cls(lname, lcfg, self))
        dyn = [l for l in self.layers if isinstance(l, DynamicObstacleLayer)]
        for l in self.layers:
            if isinstance(l, ObstacleLayer) and dyn:
                l.owner = dyn[0].owns
        self.updates = 0
        self._published = None  # (shape, resolution, origin, values) last handed out

    # -- structure -----------------------------------------------------------------------
    def layer(self, name: str):
        for l in self.layers:
            if l.name == name:
                return l
        raise CostmapError("%s: no layer %r (layers: %s)" % (self.name, name, ", ".join(l.name for l in self.layers)))

    def layers_of(self, cls):
        return [l for l in self.layers if isinstance(l, cls)]

    def resize_to(self, rows: int, cols: int, resolution: float, origin) -> None:
        """A fixed costmap takes the static map's geometry (re-allocated, never garbled)."""
        m = self.master
        if m.shape == (rows, cols) and abs(m.resolution - resolution) < 1e-12 and np.allclose(m.origin, origin):
            return
        self.master = CostGrid(rows, cols, resolution, origin, m.default)
        for l in self.layers:
            l.match_size(self.master)

    # -- the update cycle ----------------------------------------------------------------
    def update(self, robot_pose, now: float = math.nan):
        """One updateMap: move a rolling window, the layers' bounds, then their costs.
        Returns the changed bounds [x0, y0, x1, y1] (world, may be empty)."""
        x, y, th = (float(v) for v in robot_pose)
        if not all(math.isfinite(v) for v in (x, y, th)):
            raise CostmapError("%s: robot pose must be finite" % self.name)
        m = self.master
        if self.cfg.rolling_window:
            h, w = m.shape
            m.update_origin((x - 0.5 * w * m.resolution, y - 0.5 * h * m.resolution))
            for l in self.layers:
                l.match_size(m)
        for l in self.layers:
            if isinstance(l, DynamicObstacleLayer):
                l.set_time(now)
        bounds = [math.inf, math.inf, -math.inf, -math.inf]
        for l in self.layers:
            if l.enabled:
                l.update_bounds((x, y, th), bounds)
        m.reset()
        for l in self.layers:
            if l.enabled:
                l.update_costs(self.master, bounds)
        self.updates += 1
        return bounds

    def clear(self) -> None:
        """clear_costmaps: forget every observation (the static map stays)."""
        for l in self.layers:
            if not isinstance(l, StaticLayer):
                l.reset()

    def stale(self, now: float) -> List[str]:
        return [s for l in self.layers for s in l.stale(now)]

    # -- what is published ---------------------------------------------------------------
    def occupancy(self) -> np.ndarray:
        """(H, W) int8 nav_msgs/OccupancyGrid values of the master, as costmap_2d publishes them."""
        return to_occupancy(self.master.costs)

    def publication(self):
        """What to publish now: ("full", values) when the geometry changed, on the first call,
        with always_send_full_costmap, or when a quarter or more of the cells changed;
        ("update", x, y, width, height, values) for the changed box; None when nothing changed."""
        m = self.master
        vals = self.occupancy()
        geo = (m.shape, m.resolution, tuple(np.round(m.origin, 9)))
        prev = self._published
        self._published = (geo, vals)
        if prev is None or prev[0] != geo or self.cfg.always_send_full_costmap:
            return ("full", vals)
        diff = np.argwhere(prev[1] != vals)
        if len(diff) == 0:
            return None
        (r0, c0), (r1, c1) = diff.min(0), diff.max(0) + 1
        if (r1 - r0) * (c1 - c0) * 4 >= vals.size:
            return ("full", vals)
        return ("update", int(c0), int(r0), int(c1 - c0), int(r1 - r0), vals[r0:r1, c0:c1].copy())

    def last_published(self):
        """The (H, W) OccupancyGrid values last handed out by :meth:`publication` (None before)."""
        return None if self._published is None else self._published[1]

    def lethal_grid(self, resolution: float = 0.1, unknown_is_occupied: bool = True) -> GridMap:
        """The planners' map (see :func:`npfield_ros1.costmap.source.planner_grid`)."""
        from npfield_ros1.costmap.source import planner_grid

        return planner_grid(self.occupancy(), self.master.resolution, tuple(self.master.origin), resolution,
                            unknown_is_occupied)
