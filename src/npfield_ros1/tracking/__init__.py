"""Dynamic-obstacle tracking from 2D laser points: static-map filtering, clustering, a
constant-velocity Kalman filter per track (filterpy), gated assignment (scipy) and track
birth and death. ROS-free; the obstacle_tracker node feeds it map-frame points and its
static map (a map topic's, or :func:`octomap_static_map` of an OctoMap file)."""

from npfield_ros1.tracking.static_map import octomap_static_map
from npfield_ros1.tracking.tracker import ObstacleTracker, ScanView, Track, TrackerConfig, TrackingError

__all__ = ["ObstacleTracker", "ScanView", "Track", "TrackerConfig", "TrackingError", "octomap_static_map"]
