"""Dynamic-obstacle tracking from 2D laser points: static-map filtering, clustering, a
constant-velocity Kalman filter per track (filterpy), gated assignment (scipy) and track
birth and death. ROS-free; the obstacle_tracker node feeds it map-frame points."""

from npfield_ros1.tracking.tracker import ObstacleTracker, Track, TrackerConfig, TrackingError

__all__ = ["ObstacleTracker", "Track", "TrackerConfig", "TrackingError"]
