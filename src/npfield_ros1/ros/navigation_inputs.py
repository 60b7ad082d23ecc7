"""What the navigation node reads each control cycle: the newest costmaps (reassembled
from full grids and updates), odometry, tracked obstacles and the robot's pose from tf,
each checked for age and finiteness. A snapshot names every input that is missing, stale
or malformed, so the control loop can stop the robot and say why."""

import math
import threading
from dataclasses import dataclass, field
from typing import List, Optional

import cv2
import numpy as np
import rospy
import tf2_ros
from map_msgs.msg import OccupancyGridUpdate
from nav_msgs.msg import OccupancyGrid, Odometry

from npfield_ros1.costmap import CostmapError, CostmapTopicPair
from npfield_ros1.geometry import ObstacleSet, transform_points
from npfield_ros1.maps import MapError
from npfield_ros1.msg import DynamicObstacleArray
from npfield_ros1.ros.conversions import grid_from_msg, obstacle_from_msg, pose_from_transform
from npfield_ros1.ros.errors import RosInterfaceError

INPUT_ERRORS = (RosInterfaceError, CostmapError, MapError, tf2_ros.TransformException, ValueError, cv2.error)


@dataclass
class Snapshot:
    pose: Optional[tuple] = None  # (x, y, yaw) of the base in the global frame
    velocity: tuple = (0.0, 0.0)  # (v, w) from odometry
    global_grid: object = None  # GridMap (0.1 m, global frame)
    local_grid: object = None  # GridMap (0.1 m, the local costmap's frame)
    local_pose: tuple = (0.0, 0.0, 0.0)  # the local costmap's frame in the global frame
    obstacles: ObstacleSet = field(default_factory=ObstacleSet)
    newest_stamp: float = 0.0  # s: the newest input stamp (for the end-to-end latency)
    problems: List[str] = field(default_factory=list)  # reasons to stop the robot
    warnings: List[str] = field(default_factory=list)  # degraded but safe (e.g. no tracked obstacles)


class _Costmap:
    """One costmap topic pair with a cached planner grid."""

    def __init__(self, topic: str, rejections):
        self.topic, self.rejections = topic, rejections
        self.pair = CostmapTopicPair()
        self.version, self.grid_version, self.grid = 0, -1, None
        self.stamp = 0.0
        # Everything a callback reads exists before the subscribers do: a latched
        # costmap can arrive on rospy's thread before the constructor returns.
        self.lock = threading.Lock()
        self.subs = [rospy.Subscriber(topic, OccupancyGrid, self.on_full, queue_size=1),
                     rospy.Subscriber(topic + "_updates", OccupancyGridUpdate, self.on_update, queue_size=10)]

    def on_full(self, msg):
        try:
            g = grid_from_msg(msg, self.topic)
            with self.lock:
                self.pair.on_costmap(g.data, g.resolution, g.origin, msg.header.frame_id)
                self.version += 1
                self.stamp = msg.header.stamp.to_sec()
        except INPUT_ERRORS as exc:
            self.rejections("rejected %s: %s" % (self.topic, exc))

    def on_update(self, msg):
        try:
            data = np.frombuffer(bytes(bytearray(np.asarray(msg.data, np.int8).tobytes())), np.int8)
            with self.lock:
                self.pair.on_update(int(msg.x), int(msg.y), int(msg.width), int(msg.height), data, msg.header.frame_id)
                self.version += 1
                self.stamp = msg.header.stamp.to_sec()
        except INPUT_ERRORS as exc:
            self.rejections("rejected %s_updates: %s" % (self.topic, exc))

    def planner_grid(self):
        """(GridMap or None, frame, stamp); the 0.1 m grid is rebuilt only after a change."""
        with self.lock:
            if not self.pair.ready:
                return None, "", 0.0
            if self.grid_version != self.version:
                try:
                    self.grid = self.pair.planner_grid(0.1, True)
                except INPUT_ERRORS as exc:  # e.g. a resolution whose 0.1 m grid is over the cell limit
                    self.rejections("rejected %s: %s" % (self.topic, exc))
                    self.pair, self.grid = CostmapTopicPair(), None  # unusable until the next full costmap
                self.grid_version = self.version
                if self.grid is None:
                    return None, "", 0.0
            return self.grid, self.pair.frame, self.stamp


class NavigationInputs:
    def __init__(self, cfg, rejections, clock):
        self.cfg, self.rejections, self.clock = cfg, rejections, clock
        self.buffer = tf2_ros.Buffer(rospy.Duration(10.0))
        self.listener = tf2_ros.TransformListener(self.buffer)
        self.global_costmap = _Costmap(rospy.resolve_name("~global_costmap/costmap"), rejections)
        self.local_costmap = _Costmap(rospy.resolve_name("~local_costmap/costmap"), rejections)
        self.lock = threading.Lock()
        self.odom_arrived = threading.Condition(self.lock)  # the control clock's phase follows odometry
        self.odom = None  # (stamp, v, w)
        self.obstacles = None  # (stamp, frame, [MovingObstacle])
        self.odom_topic = rospy.resolve_name(cfg.odom_topic)
        self.obstacles_topic = rospy.resolve_name(cfg.obstacles_topic)
        # Small messages read for their freshness: no Nagle delay (it can hold one up to 40 ms).
        self.sub_odom = rospy.Subscriber(self.odom_topic, Odometry, self.on_odom, queue_size=1, tcp_nodelay=True)
        self.sub_obstacles = rospy.Subscriber(self.obstacles_topic, DynamicObstacleArray, self.on_obstacles,
                                              queue_size=1, tcp_nodelay=True)

    def on_odom(self, msg):
        v, w = msg.twist.twist.linear.x, msg.twist.twist.angular.z
        finite = math.isfinite(v) and math.isfinite(w)
        if not finite:
            self.rejections("rejected %s: non-finite twist" % self.odom_topic)
        with self.odom_arrived:
            # a NaN odometry stops the robot until a finite one arrives, and still marks the phase
            self.odom = (msg.header.stamp.to_sec(), float(v), float(w)) if finite else None
            self.clock.on_arrival(rospy.get_time())
            self.odom_arrived.notify_all()

    def on_obstacles(self, msg):
        topic = self.obstacles_topic
        try:
            if msg.obstacles and not msg.header.frame_id:
                raise RosInterfaceError("%s: empty header.frame_id" % topic)
            obs = [obstacle_from_msg(m, topic, msg.header.stamp.to_sec()) for m in msg.obstacles]
        except INPUT_ERRORS as exc:
            self.rejections("rejected %s: %s" % (topic, exc))
            return
        with self.lock:
            self.obstacles = (msg.header.stamp.to_sec(), msg.header.frame_id, obs)

    def wait_for_odometry(self):
        """Wait, when the control clock asks for it, for the odometry message of this
        cycle's window (the cycle starts on it)."""
        with self.odom_arrived:
            wait = self.clock.wait_needed(rospy.get_time())
            if wait > 0.0:
                seen = self.clock.arrival
                self.odom_arrived.wait_for(lambda: self.clock.arrival != seen, wait)

    def _transform(self, target, source, what, snap, now):
        """(x, y, yaw) of ``source`` in ``target`` (newest), or None with the problem recorded."""
        try:
            tf = self.buffer.lookup_transform(target, source, rospy.Time(0))
            pose, _ = pose_from_transform(tf)
        except INPUT_ERRORS as exc:
            snap.problems.append("no transform %s <- %s (%s): %s" % (target, source, what, exc))
            return None
        stamp = tf.header.stamp.to_sec()
        if stamp > 0 and now - stamp > self.cfg.transform_tolerance:
            snap.problems.append("stale transform %s <- %s: %.2f s old (transform_tolerance %.2f s)" % (
                target, source, now - stamp, self.cfg.transform_tolerance))
            return None
        snap.newest_stamp = max(snap.newest_stamp, stamp)
        return pose

    def snapshot(self) -> Snapshot:
        cfg, snap = self.cfg, Snapshot()
        now = rospy.get_time()
        snap.pose = self._transform(cfg.global_frame, cfg.robot_base_frame, "robot pose", snap, now)
        with self.lock:
            odom, obstacles = self.odom, self.obstacles
        topic = self.odom_topic
        if odom is None:
            snap.problems.append("no finite odometry on %s" % topic)
        elif now - odom[0] > cfg.transform_tolerance:
            snap.problems.append("stale odometry on %s: %.2f s old (transform_tolerance %.2f s)" % (
                topic, now - odom[0], cfg.transform_tolerance))
        else:
            snap.velocity = odom[1:]
            snap.newest_stamp = max(snap.newest_stamp, odom[0])
        snap.global_grid, _, _ = self.global_costmap.planner_grid()
        if snap.global_grid is None:
            snap.problems.append("no global costmap on %s" % self.global_costmap.topic)
        grid, frame, stamp = self.local_costmap.planner_grid()
        if grid is None:
            snap.problems.append("no local costmap on %s" % self.local_costmap.topic)
        else:
            local_pose = self._transform(cfg.global_frame, frame or cfg.global_frame, "local costmap", snap, now)
            if local_pose is not None:
                snap.local_grid, snap.local_pose = grid, local_pose
                self._check_window(snap, grid, local_pose)
                snap.newest_stamp = max(snap.newest_stamp, stamp)
        self._obstacles(snap, obstacles, now)
        return snap

    def _check_window(self, snap, grid, local_pose):
        """A rolling window follows the robot: one the robot has driven far from the centre
        of is no longer being updated (its node died or lost its inputs)."""
        if snap.pose is None:
            return
        h, w = grid.shape
        centre = transform_points(np.array([[grid.origin[0] + 0.5 * w * grid.resolution,
                                              grid.origin[1] + 0.5 * h * grid.resolution]]), local_pose)[0]
        off = math.hypot(snap.pose[0] - centre[0], snap.pose[1] - centre[1])
        limit = self.cfg.local_costmap_offset * min(h, w) * grid.resolution
        if off > limit:
            snap.problems.append("stale local costmap on %s: the robot is %.2f m from its centre (limit %.2f m)" % (
                self.local_costmap.topic, off, limit))
            snap.local_grid = None

    def _obstacles(self, snap, obstacles, now):
        topic = self.obstacles_topic
        if obstacles is None or now - obstacles[0] > self.cfg.obstacles_timeout:
            snap.warnings.append("no recent tracked obstacles on %s (walkers only as costmap cells)" % topic)
            return
        stamp, frame, obs = obstacles
        if frame and frame != self.cfg.global_frame and obs:
            try:
                tf = self.buffer.lookup_transform(self.cfg.global_frame, frame, rospy.Time(0))
                pose, _ = pose_from_transform(tf)
            except INPUT_ERRORS as exc:
                snap.warnings.append("tracked obstacles dropped, no transform %s <- %s: %s" % (
                    self.cfg.global_frame, frame, exc))
                return
            obs = [o.transformed(pose) for o in obs]
        snap.obstacles = ObstacleSet(list(obs))
        snap.newest_stamp = max(snap.newest_stamp, stamp)
