"""Occupancy maps: procedural generators and importers, all resampled to a metric grid.

A :class:`GridMap` holds ``data[row, col]`` (row = y, upwards, as ``nav_msgs/OccupancyGrid``)
with values 0..100 and -1 for unknown, its resolution [m/cell] and the map-frame
position of the lower-left corner of cell (0, 0).
"""

from npfield_ros1.maps.errors import MapError
from npfield_ros1.maps.gridmap import GridMap, crop_cells, resample
from npfield_ros1.maps.generators import city_map, office_map
from npfield_ros1.maps.importers import load_image_map, load_map_server, load_movingai, load_map
from npfield_ros1.maps.window import LocalWindow, crop_window
from npfield_ros1.maps.writers import save_map_server

__all__ = [
    "MapError",
    "GridMap",
    "crop_cells",
    "resample",
    "LocalWindow",
    "crop_window",
    "city_map",
    "office_map",
    "load_image_map",
    "load_map_server",
    "load_movingai",
    "load_map",
    "save_map_server",
]
