"""obstacle_tracker node: walkers from the laser.

In: ``front/scan`` (sensor_msgs/LaserScan), ``map`` (nav_msgs/OccupancyGrid, the static map
that explains returns; remap to ``rtabmap/grid_map`` with RTAB-Map) or none with
``~octomap_file`` (an OctoMap's band projected once at start; a missing or malformed file:
the node exits 2 naming it), TF from the scan's frame to ``~map_frame``.
Out: ``obstacles`` (npfield_ros1/DynamicObstacleArray, map frame), ``~markers``
(visualization_msgs/MarkerArray: boxes, velocity arrows, ids), ``~rejected``
(std_msgs/UInt32, latched: malformed scans or maps and scans without a transform, except
while the first transform is awaited for ``~transform_grace`` s),
``/diagnostics`` (1 Hz: OK tracking, WARN waiting for the map or the first scan, ERROR when
no scan was processed within ``~scan_timeout``; the value ``static map`` says which map is
held).
"""

import math
import time
from dataclasses import dataclass, field

import cv2
import numpy as np
import rospy
import tf2_ros
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Point
from nav_msgs.msg import OccupancyGrid
from sensor_msgs.msg import LaserScan
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from npfield_ros1.config import ConfigError
from npfield_ros1.maps import MapError
from npfield_ros1.msg import DynamicObstacleArray
from npfield_ros1.ros.conversions import (grid_from_msg, obstacle_msg, pose_from_transform, quaternion_from_yaw,
                                         scan_from_msg)
from npfield_ros1.ros.errors import RosInterfaceError
from npfield_ros1.ros.node import Rejections, TransformWait, diagnostics, publish, run
from npfield_ros1.tracking import ObstacleTracker, ScanView, TrackerConfig, TrackingError, octomap_static_map


@dataclass
class TrackerNodeConfig:
    tracker: TrackerConfig = field(default_factory=TrackerConfig)  # the ROS-free tracker's parameters
    map_frame: str = "map"  # frame of the output and of the static map
    transform_timeout: float = 0.1  # s to wait for the scan's transform (one scan period)
    transform_grace: float = 2.0  # s after the first scan in which a missing transform is awaited, not counted
    require_map: bool = True  # without a static map every return would start a track
    time_jump_reset: float = 2.0  # s: a scan this much older than the last is a clock reset (older ones: dropped)
    scan_timeout: float = 1.0  # s without a processed scan before /diagnostics says ERROR (ten scan periods)
    octomap_file: str = ""  # an OctoMap (.bt / .ot, in map_frame) as the static map instead of the map topic; empty: the topic
    # The band projected: the folded base's (config/footprints.yaml height_bands), whatever
    # footprint the costmaps plan with. The laser scans one plane from the top plate, inside
    # the base band: what it hits there (walls, table legs) must be static. The arm band
    # would add table tops the beams pass under, hiding the walkers beside their edges.
    octomap_footprint: str = "husky_folded"
    octomap_resolution: float = 0.05  # m per projected cell: the costmaps' cells, well under 2 * static_margin

    def __post_init__(self):
        if not self.map_frame or not self.transform_timeout >= 0 or not self.time_jump_reset > 0:
            raise ConfigError("~map_frame must be set, ~transform_timeout >= 0 and ~time_jump_reset > 0")
        if not self.transform_grace >= 0:
            raise ConfigError("~transform_grace must be >= 0")
        if not self.scan_timeout > 0:
            raise ConfigError("~scan_timeout must be > 0")
        if self.octomap_file:
            coarsest = 2.0 * self.tracker.static_margin  # coarser cells could explain no return (the tracker refuses them)
            if not (math.isfinite(self.octomap_resolution) and 0 < self.octomap_resolution < coarsest):
                raise ConfigError("~octomap_resolution must be > 0 and finer than twice tracker.static_margin "
                                  "(%g m), got %r" % (coarsest, self.octomap_resolution))
            if not self.octomap_footprint:
                raise ConfigError("~octomap_footprint must name a height band of config/footprints.yaml")


class ObstacleTrackerNode:
    def __init__(self, cfg: TrackerNodeConfig):
        self.cfg = cfg
        self.tracker = ObstacleTracker(cfg.tracker)
        self.static_map = "none yet"  # which map the tracker holds, for /diagnostics
        if cfg.octomap_file:  # read before anything is advertised: a bad file ends the node (exit 2)
            grid = octomap_static_map(cfg.octomap_file, cfg.octomap_footprint, cfg.octomap_resolution, cfg.map_frame)
            self.tracker.set_static_map(grid)
            lo, hi = grid.meta["band"]
            self.static_map = "%s (%s band %g-%g m), %d x %d cells at %g m" % (
                cfg.octomap_file, cfg.octomap_footprint, lo, hi, grid.shape[1], grid.shape[0], grid.resolution)
            rospy.loginfo("obstacle_tracker: the static map is %s (no map topic)" % self.static_map)
        self.buffer = tf2_ros.Buffer(rospy.Duration(10.0))
        self.listener = tf2_ros.TransformListener(self.buffer)
        self.pub = rospy.Publisher("obstacles", DynamicObstacleArray, queue_size=2)
        self.pub_markers = rospy.Publisher("~markers", MarkerArray, queue_size=2)
        self.rejections = Rejections("obstacle_tracker")
        self.tf_wait = TransformWait("obstacle_tracker", cfg.transform_grace)
        self._last_ids = set()
        self.scans, self.last_scan, self.n_tracks = 0, None, 0  # processed scans, wall time of the last
        # Names resolved before subscribing: a latched map can reach on_map first.
        self.map_topic, self.scan_topic = rospy.resolve_name("map"), rospy.resolve_name("front/scan")
        self.diag, self.diag_timer = diagnostics(rospy.get_name(), "obstacle tracker", self.on_diagnostics)
        self.sub_map = (None if cfg.octomap_file else  # the OctoMap is the static map: no topic
                        rospy.Subscriber(self.map_topic, OccupancyGrid, self.on_map, queue_size=1))
        self.sub_scan = rospy.Subscriber(self.scan_topic, LaserScan, self.on_scan, queue_size=1)

    def _reject(self, what: str, exc) -> None:
        self.rejections("rejected %s: %s" % (what, exc))

    def on_map(self, msg: OccupancyGrid):
        try:
            if msg.header.frame_id and msg.header.frame_id != self.cfg.map_frame:
                raise RosInterfaceError("%s: frame %r, expected %r" % (self.map_topic, msg.header.frame_id,
                                                                        self.cfg.map_frame))
            grid = grid_from_msg(msg, self.map_topic)
            self.tracker.set_static_map(grid)
            self.static_map = "%s, %d x %d cells at %g m" % (self.map_topic, grid.shape[1], grid.shape[0],
                                                             grid.resolution)
        except (RosInterfaceError, MapError, TrackingError, cv2.error) as exc:
            self._reject("map", exc)

    def on_scan(self, msg: LaserScan):
        topic = self.scan_topic
        try:
            angles, ranges = scan_from_msg(msg, topic)
        except RosInterfaceError as exc:
            self._reject("scan on %s" % topic, exc)
            return
        try:
            tf = self.buffer.lookup_transform(self.cfg.map_frame, msg.header.frame_id, msg.header.stamp,
                                              rospy.Duration(self.cfg.transform_timeout))
            (sx, sy, yaw), _ = pose_from_transform(tf)
        except tf2_ros.TransformException as exc:
            if not self.tf_wait.tolerated(exc):  # the first scans may come before their transform
                self._reject("scan on %s" % topic, exc)
            return
        except RosInterfaceError as exc:
            self._reject("scan on %s" % topic, exc)
            return
        self.tf_wait.succeeded()
        if self.cfg.require_map and not self.tracker.has_map:
            rospy.logwarn_throttle(5.0, "obstacle_tracker: waiting for a map on %s" % self.map_topic)
            return
        stamp, last = msg.header.stamp.to_sec(), self.tracker.t
        if last is not None and stamp < last - 1e-6:
            if last - stamp < self.cfg.time_jump_reset:
                # Out of order or late (two drivers, a slow transport): drop it, keep the tracks.
                self._reject("scan on %s" % topic, "stamp %.3f s older than the last scan's: dropped" % (last - stamp))
                return
            rospy.logwarn("obstacle_tracker: the clock went back %.1f s (a rosbag loop or a restart): tracks reset, "
                          "static map kept" % (last - stamp))
            self.tracker.reset()
        ok = np.isfinite(ranges)  # NaN beams (no or invalid return, REP 117) carry no point
        a = angles[ok] + yaw
        pts = np.column_stack([sx + ranges[ok] * np.cos(a), sy + ranges[ok] * np.sin(a)])
        try:
            view = ScanView.from_scan(yaw, msg.angle_min, msg.angle_increment, ranges, msg.range_max)
            tracks = self.tracker.update(pts, (sx, sy), msg.header.stamp.to_sec(), view)
        except TrackingError as exc:
            self._reject("scan on %s" % topic, exc)
            return
        self.scans, self.last_scan, self.n_tracks = self.scans + 1, time.monotonic(), len(tracks)
        self.publish(tracks, msg.header.stamp)

    def on_diagnostics(self, stat):
        age = None if self.last_scan is None else time.monotonic() - self.last_scan
        if self.cfg.require_map and not self.tracker.has_map:
            stat.summary(DiagnosticStatus.WARN, "waiting for a map on %s" % self.map_topic)
        elif age is None:
            stat.summary(DiagnosticStatus.WARN, "waiting for the first scan on %s (with its transform to %s)"
                         % (self.scan_topic, self.cfg.map_frame))
        elif age > self.cfg.scan_timeout:
            stat.summary(DiagnosticStatus.ERROR, "no scan processed on %s for %.1f s: obstacles are stale"
                         % (self.scan_topic, age))
        else:
            stat.summary(DiagnosticStatus.OK, "tracking %d obstacles" % self.n_tracks)
        stat.add("static map", self.static_map)
        stat.add("tracks", str(self.n_tracks))
        stat.add("scans processed", str(self.scans))
        stat.add("seconds since the last scan", "never" if age is None else "%.2f" % age)
        stat.add("rejected inputs", str(self.rejections.count))
        return stat

    @staticmethod
    def _measured(header, track):
        """The array's header with the stamp of the track's last measurement: a track
        coasting through the laser's blind sector is a prediction, which a costmap does not
        mark (costmap_converter's obstacles carry a header each for this)."""
        if track.unseen <= 0:
            return header
        h = Header(frame_id=header.frame_id)
        h.stamp = rospy.Time.from_sec(max(header.stamp.to_sec() - track.unseen, 1e-9))
        return h

    def publish(self, tracks, stamp):
        arr = DynamicObstacleArray()
        arr.header.stamp, arr.header.frame_id = stamp, self.cfg.map_frame
        arr.obstacles = [obstacle_msg(t.id, t.x, t.y, t.heading, t.vx, t.vy, t.length, t.width,
                                      self._measured(arr.header, t), t.covariance[2:, 2:]) for t in tracks]
        publish(self.pub, arr)
        markers = MarkerArray()
        ids = set()
        for t in tracks:
            ids.add(t.id)
            box = Marker(header=arr.header, ns="tracks", id=t.id, type=Marker.CUBE, action=Marker.ADD)
            box.pose.position.x, box.pose.position.y, box.pose.position.z = t.x, t.y, 0.85
            box.pose.orientation = quaternion_from_yaw(t.heading)
            box.scale.x, box.scale.y, box.scale.z = t.length, t.width, 1.7
            box.color = ColorRGBA(0.9, 0.4, 0.1, 0.6)
            box.lifetime = rospy.Duration(0.5)
            arrow = Marker(header=arr.header, ns="velocity", id=t.id, type=Marker.ARROW, action=Marker.ADD)
            arrow.points = [Point(t.x, t.y, 1.8), Point(t.x + t.vx, t.y + t.vy, 1.8)]
            arrow.pose.orientation.w = 1.0
            arrow.scale.x, arrow.scale.y, arrow.scale.z = 0.05, 0.1, 0.1
            arrow.color = ColorRGBA(0.1, 0.3, 0.9, 0.9)
            arrow.lifetime = rospy.Duration(0.5)
            text = Marker(header=arr.header, ns="ids", id=t.id, type=Marker.TEXT_VIEW_FACING, action=Marker.ADD)
            text.pose.position.x, text.pose.position.y, text.pose.position.z = t.x, t.y, 2.0
            text.pose.orientation.w = 1.0
            text.scale.z = 0.3
            text.color = ColorRGBA(1.0, 1.0, 1.0, 1.0)
            text.text = "%d  %.2f m/s" % (t.id, t.speed)
            text.lifetime = rospy.Duration(0.5)
            markers.markers += [box, arrow, text]
        for gone in self._last_ids - ids:
            for ns in ("tracks", "velocity", "ids"):
                markers.markers.append(Marker(header=arr.header, ns=ns, id=gone, action=Marker.DELETE))
        self._last_ids = ids
        publish(self.pub_markers, markers)


def main():
    return run("obstacle_tracker", TrackerNodeConfig, ObstacleTrackerNode)
