"""Planar geometry: footprint polygons, point-in-polygon queries, rigid transforms.

Conventions: poses are ``(x, y, theta)`` in metres and radians; polygons are ``(K, 2)``
arrays of vertices in the body frame (``_base``), stored counter-clockwise.
"""

from npfield_ros1.geometry.errors import GeometryError
from npfield_ros1.geometry.obstacles import MovingObstacle, ObstacleSet, covering_circles
from npfield_ros1.geometry.path import path_length, point_at, project, reference_trajectory, validate_path, wrap_angle
from npfield_ros1.geometry.polygon import (
    Footprint,
    load_footprints,
    points_in_polygon,
    polygon_distance,
    rectangle_polygon,
    transform_points,
    validate_polygon,
    validate_pose,
)
from npfield_ros1.geometry.raster import ObstacleConfig, obstacle_cells, obstacle_cells_batch

__all__ = [
    "GeometryError",
    "MovingObstacle",
    "ObstacleSet",
    "covering_circles",
    "path_length",
    "point_at",
    "project",
    "reference_trajectory",
    "validate_path",
    "wrap_angle",
    "Footprint",
    "load_footprints",
    "points_in_polygon",
    "polygon_distance",
    "rectangle_polygon",
    "transform_points",
    "validate_polygon",
    "validate_pose",
    "ObstacleConfig",
    "obstacle_cells",
    "obstacle_cells_batch",
]
