"""``static``: costmap_2d's StaticLayer. The SLAM map (Cartographer ``/map``: 0..100 and
-1; RTAB-Map ``/rtabmap/grid_map``: ternary) read with costmap_2d's interpretValue, with
``map_updates`` patches applied. In a fixed costmap a map of another size, resolution or
origin re-allocates the master; in a rolling window each master cell reads the map cell
under its centre (the map is given in the costmap's global frame, or with the transform
from the map frame to it).

The map may instead come from an OctoMap file (``octomap_file``, ``.bt`` / ``.ot``): its
voxels in the costmap's ``footprint_height_band`` (the active footprint's) projected at the
costmap's resolution (:mod:`npfield_ros1.maps.octomap`), given to :meth:`StaticLayer.set_map`
once at construction, as a latched map topic would; the node then subscribes to nothing.
"""

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from npfield_ros1.config import ConfigError
from npfield_ros1.costmap.costs import FREE_SPACE, LETHAL_OBSTACLE, NO_INFORMATION
from npfield_ros1.costmap.errors import CostmapError
from npfield_ros1.costmap.layers.base import Layer, grow
from npfield_ros1.maps import GridMap, MapError
from npfield_ros1.maps.octomap import HeightBand, load_octomap


@dataclass
class StaticLayerConfig:
    enabled: bool = True
    map_topic: str = "map"  # costmap_2d's default
    subscribe_to_updates: bool = False  # apply <map_topic>_updates patches (Husky sets true)
    first_map_only: bool = False  # ignore maps after the first
    track_unknown_space: bool = True  # -1 stays unknown (else free)
    use_maximum: bool = False  # max with the layers below instead of overwriting
    trinary_costmap: bool = True  # below the lethal threshold is free (else scaled)
    lethal_cost_threshold: int = 100  # map value from which a cell is lethal
    unknown_cost_value: int = -1  # map value meaning unknown
    octomap_file: str = ""  # an OctoMap (.bt / .ot) as the map instead of map_topic; empty: the topic
    octomap_frame: str = "map"  # the OctoMap's frame (octomap_server's frame_id default)
    octomap_resolution: float = 0.0  # m per projected cell; 0: the costmap's resolution

    def __post_init__(self):
        if not -1 <= self.unknown_cost_value <= 255:
            raise ConfigError("static.unknown_cost_value must be a map value (-1..255)")
        if not (self.octomap_resolution >= 0 and math.isfinite(self.octomap_resolution)):
            raise ConfigError("static.octomap_resolution must be >= 0 (0: the costmap's resolution)")
        self.lethal_cost_threshold = max(0, min(int(self.lethal_cost_threshold), 100))  # costmap_2d clamps it


def interpret(values: np.ndarray, cfg: StaticLayerConfig) -> np.ndarray:
    """costmap_2d's interpretValue on OccupancyGrid values (read as unsigned char)."""
    v = np.asarray(values).astype(np.int16) & 0xFF  # int8 -1 -> 255, as the C++ reads it
    unknown = v == (cfg.unknown_cost_value & 0xFF)
    out = np.where(v >= cfg.lethal_cost_threshold, LETHAL_OBSTACLE,
                   FREE_SPACE if cfg.trinary_costmap else
                   np.floor(v / max(cfg.lethal_cost_threshold, 1) * LETHAL_OBSTACLE)).astype(np.int16)
    out = np.where(unknown, NO_INFORMATION if cfg.track_unknown_space else FREE_SPACE, out)
    return out.astype(np.uint8)


def octomap_grid(name: str, cfg: StaticLayerConfig, costmap_cfg) -> GridMap:
    """The layer's OctoMap projected over the costmap's footprint_height_band, named after
    the OctoMap's frame (the map's frame, as a map message's header gives it)."""
    band = costmap_cfg.footprint_height_band
    if not band:
        raise CostmapError("%s: octomap_file %s needs the costmap's footprint_height_band [z_min, z_max]"
                           % (name, cfg.octomap_file))
    res = cfg.octomap_resolution or costmap_cfg.resolution
    try:
        return load_octomap(cfg.octomap_file).project(HeightBand.parse(band, "footprint_height_band"), res,
                                                      cfg.octomap_frame)
    except MapError as exc:
        raise CostmapError("%s.octomap_file: %s" % (name, exc)) from None


class StaticLayer(Layer):
    def __init__(self, name, cfg: StaticLayerConfig, costmap):
        super().__init__(name, cfg, costmap)
        self.map: Optional[GridMap] = None
        self.costs = None  # (H, W) interpreted map
        self.map_to_global = (0.0, 0.0, 0.0)  # pose of the map frame in the costmap's global frame
        self.dirty = None  # world bounds changed since the last update
        self.maps_received = 0
        if cfg.octomap_file:
            self.set_map(octomap_grid("%s.%s" % (costmap.name, name), cfg, costmap.cfg))

    def set_map(self, grid: GridMap) -> None:
        """A full map (the map topic)."""
        if self.cfg.first_map_only and self.map is not None:
            return
        h, w = grid.shape
        o = grid.origin
        if not self.costmap.cfg.rolling_window:  # first: a map the costmap cannot take changes nothing
            self.costmap.resize_to(h, w, grid.resolution, o)
        self.map, self.costs = grid, interpret(grid.data, self.cfg)
        self.maps_received += 1
        self.dirty = [o[0], o[1], o[0] + w * grid.resolution, o[1] + h * grid.resolution]

    def apply_update(self, x: int, y: int, width: int, height: int, data) -> None:
        """A map_msgs/OccupancyGridUpdate patch (cells, row-major)."""
        if self.map is None:
            raise CostmapError("%s: map update before any map" % self.name)
        data = np.asarray(data)
        h, w = self.map.shape
        if min(x, y) < 0 or width < 0 or height < 0 or x + width > w or y + height > h:
            raise CostmapError("%s: update %dx%d at (%d, %d) outside the %dx%d map" % (self.name, width, height, x, y, w, h))
        if data.size != width * height:
            raise CostmapError("%s: update has %d values for %dx%d cells" % (self.name, data.size, width, height))
        patch = data.reshape(height, width)
        self.map.data[y:y + height, x:x + width] = patch
        self.costs[y:y + height, x:x + width] = interpret(patch, self.cfg)
        r, o = self.map.resolution, self.map.origin
        self.dirty = [o[0] + x * r, o[1] + y * r, o[0] + (x + width) * r, o[1] + (y + height) * r]

    def set_transform(self, pose) -> None:
        self.map_to_global = tuple(float(v) for v in pose)

    def update_bounds(self, robot_pose, bounds):
        if self.costs is None:
            return
        if self.costmap.cfg.rolling_window:
            m = self.costmap.master
            h, w = m.shape
            grow(bounds, m.origin[0], m.origin[1], m.origin[0] + w * m.resolution, m.origin[1] + h * m.resolution)
        elif self.dirty is not None:
            grow(bounds, *self.dirty)
        self.dirty = None

    def update_costs(self, master, bounds):
        if self.costs is None:
            return
        if self.costmap.cfg.rolling_window or not self._aligned(master):
            vals = self._sample(master)
        else:
            vals = self.costs
        if self.cfg.use_maximum:
            keep = vals != NO_INFORMATION
            old = master.costs
            master.costs = np.where(keep & ((old == NO_INFORMATION) | (old < vals)), vals, old).astype(np.uint8)
        else:
            master.costs[:] = vals  # costmap_2d's updateWithTrueOverwrite: unknown included

    def _aligned(self, master) -> bool:
        g = self.map
        return (master.shape == g.shape and abs(master.resolution - g.resolution) < 1e-12
                and np.allclose(master.origin, g.origin) and self.map_to_global == (0.0, 0.0, 0.0))

    def _sample(self, master) -> np.ndarray:
        """The map cell under each master cell centre (unknown outside the map)."""
        gx, gy = master.cell_centres()
        tx, ty, tth = self.map_to_global
        c, s = math.cos(tth), math.sin(tth)
        dx, dy = gx - tx, gy - ty
        mx, my = c * dx + s * dy, -s * dx + c * dy  # global -> map frame
        g = self.map
        col = np.floor((mx - g.origin[0]) / g.resolution).astype(np.int64)
        row = np.floor((my - g.origin[1]) / g.resolution).astype(np.int64)
        h, w = g.shape
        ok = (row >= 0) & (row < h) & (col >= 0) & (col < w)
        out = np.full(master.shape, NO_INFORMATION if self.cfg.track_unknown_space else FREE_SPACE, np.uint8)
        out[ok] = self.costs[row[ok], col[ok]]
        return out

    def reset(self):
        self.dirty = None
