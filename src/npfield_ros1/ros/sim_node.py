"""husky_sim node: the simulated Husky world speaking the real stack's topics.

In: ``husky_velocity_controller/cmd_vel`` (geometry_msgs/Twist).
Out (REP 105 frames ``map -> odom -> base_link -> front_laser``):
``husky_velocity_controller/odom`` and ``odometry/filtered`` (nav_msgs/Odometry),
``odom -> base_link`` and the static ``base_link -> front_laser`` transforms,
``front/scan`` (sensor_msgs/LaserScan); the map source chosen by ``~map_source``:

* ``cartographer``: ``map`` (OccupancyGrid, probabilities, latched, every ``~map_period``),
  ``tracked_pose`` (PoseStamped), ``map -> odom``;
* ``rtabmap``: ``rtabmap/grid_map`` (latched, ternary), ``rtabmap/localization_pose``
  (PoseWithCovarianceStamped), ``map -> odom``, and ``rtabmap_local/grid_map`` (rolling
  window from the laser, walkers in it).

Ground truth for tests on ``~ground_truth/{pose,walkers,collision,collisions,min_clearance}``;
``~rejected`` (std_msgs/UInt32, latched) counts dropped non-finite commands; ``/diagnostics``
(1 Hz: OK simulating, WARN while the robot touches something or when the clock stalled
beyond what the simulator replays).
"""

import threading
import time
from dataclasses import dataclass, field

import numpy as np
import rospy
import tf2_ros
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import (PoseStamped, PoseWithCovarianceStamped, TransformStamped, Twist)
from nav_msgs.msg import OccupancyGrid, Odometry
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Bool, Float64, UInt32

from npfield_ros1.config import ConfigError
from npfield_ros1.msg import DynamicObstacleArray
from npfield_ros1.ros.conversions import msg_from_grid, obstacle_msg, quaternion_from_yaw
from npfield_ros1.ros.node import Rejections, diagnostics, run, shutting_down
from npfield_ros1.sim.mapping import GlobalMapConfig, LocalGridConfig, cartographer_grid, local_grid, rtabmap_grid
from npfield_ros1.sim.world import SimWorld, WorldConfig

MAP_SOURCES = ("cartographer", "rtabmap")


MAX_CATCH_UP = 2.0  # s of missed clock the simulator replays at once (100 steps at 50 Hz)


@dataclass
class SimNodeConfig:
    world: WorldConfig = field(default_factory=WorldConfig)  # the simulated world (config/sim.yaml)
    map_source: str = "cartographer"  # which SLAM interface runs: cartographer | rtabmap (one at a time)
    global_map: GlobalMapConfig = field(default_factory=GlobalMapConfig)  # what the SLAM back-end publishes
    local_grid: LocalGridConfig = field(default_factory=LocalGridConfig)  # RTAB-Map's local window
    map_period: float = 1.0  # s, cartographer_occupancy_grid_node's publish_period_sec
    pose_rate: float = 50.0  # Hz of map -> odom and tracked_pose (Cartographer publishes at 200 Hz)
    localization_rate: float = 1.0  # Hz of rtabmap/localization_pose (RTAB-Map's detection rate)
    odom_rate: float = 50.0  # Hz of the odometry topics and odom -> base_link (the Husky's EKF rate)
    ground_truth_rate: float = 20.0  # Hz
    map_frame: str = "map"  # REP 105 frame names
    odom_frame: str = "odom"
    base_frame: str = "base_link"

    def __post_init__(self):
        if self.map_source not in MAP_SOURCES:
            raise ConfigError("~map_source: %r not one of %s" % (self.map_source, ", ".join(MAP_SOURCES)))
        for name in ("map_period", "pose_rate", "localization_rate", "odom_rate", "ground_truth_rate"):
            if not getattr(self, name) > 0:
                raise ConfigError("~%s must be positive" % name)


def _tf(parent, child, pose, stamp) -> TransformStamped:
    t = TransformStamped()
    t.header.stamp, t.header.frame_id, t.child_frame_id = stamp, parent, child
    t.transform.translation.x, t.transform.translation.y = pose[0], pose[1]
    t.transform.rotation = quaternion_from_yaw(pose[2])
    return t


def _pose_stamped(frame, pose, stamp) -> PoseStamped:
    p = PoseStamped()
    p.header.stamp, p.header.frame_id = stamp, frame
    p.pose.position.x, p.pose.position.y = pose[0], pose[1]
    p.pose.orientation = quaternion_from_yaw(pose[2])
    return p


class _Every:
    """Fires at most once per period of the world's clock."""

    def __init__(self, rate):
        self.period, self.next = 1.0 / rate, 0.0

    def due(self, t) -> bool:
        if t + 1e-9 < self.next:
            return False
        self.next = max(self.next + self.period, t)
        return True


class SimNode:
    def __init__(self, cfg: SimNodeConfig):
        self.cfg = cfg
        self.world = SimWorld(cfg.world)
        self.lock = threading.Lock()
        w = cfg.world
        self.pub_wheel = rospy.Publisher("husky_velocity_controller/odom", Odometry, queue_size=5)
        self.pub_filtered = rospy.Publisher("odometry/filtered", Odometry, queue_size=5)
        self.pub_scan = rospy.Publisher("front/scan", LaserScan, queue_size=2)
        self.reject = Rejections("husky_sim", period=2.0)
        gt = "~ground_truth/"
        self.pub_gt_pose = rospy.Publisher(gt + "pose", PoseStamped, queue_size=2)
        self.pub_gt_walkers = rospy.Publisher(gt + "walkers", DynamicObstacleArray, queue_size=2)
        self.pub_gt_collision = rospy.Publisher(gt + "collision", Bool, queue_size=2)
        self.pub_gt_collisions = rospy.Publisher(gt + "collisions", UInt32, queue_size=2)
        self.pub_gt_clearance = rospy.Publisher(gt + "min_clearance", Float64, queue_size=2)
        self.tf = tf2_ros.TransformBroadcaster()
        self.static_tf = tf2_ros.StaticTransformBroadcaster()
        self.static_tf.sendTransform(_tf(cfg.base_frame, w.laser.frame_id, w.laser.mount, rospy.Time.now()))
        if cfg.map_source == "cartographer":
            self.global_grid = cartographer_grid(self.world.grid, cfg.global_map)
            self.pub_map = rospy.Publisher("map", OccupancyGrid, queue_size=1, latch=True)
            self.pub_pose = rospy.Publisher("tracked_pose", PoseStamped, queue_size=5)
        else:
            self.global_grid = rtabmap_grid(self.world.grid, cfg.global_map)
            self.pub_map = rospy.Publisher("rtabmap/grid_map", OccupancyGrid, queue_size=1, latch=True)
            self.pub_pose = rospy.Publisher("rtabmap/localization_pose", PoseWithCovarianceStamped, queue_size=5)
            self.pub_local = rospy.Publisher("rtabmap_local/grid_map", OccupancyGrid, queue_size=1)
        self.due = {"odom": _Every(cfg.odom_rate), "scan": _Every(w.laser.rate), "pose": _Every(cfg.pose_rate),
                    "loc": _Every(cfg.localization_rate), "map": _Every(1.0 / cfg.map_period),
                    "gt": _Every(cfg.ground_truth_rate), "local": _Every(cfg.local_grid.rate)}
        self._published_map = False
        rospy.Subscriber("husky_velocity_controller/cmd_vel", Twist, self.on_cmd, queue_size=1)
        self._t_sim = rospy.get_time()  # clock time the world has been stepped to
        self.skipped, self.last_skip = 0.0, None  # s of clock not replayed, wall time of the last skip
        self.diag, self.diag_timer = diagnostics(rospy.get_name(), "simulator", self.on_diagnostics)
        self.timer = rospy.Timer(rospy.Duration(1.0 / w.physics_rate), self.on_tick)

    def on_cmd(self, msg: Twist):
        with self.lock:
            ok = self.world.command(msg.linear.x, msg.angular.z)
        if not ok:
            self.reject("dropped a non-finite cmd_vel")

    def on_tick(self, _event):
        now = rospy.get_time()
        # Follow the clock in fixed physics steps, carrying the remainder, so that simulated
        # time advances exactly by the elapsed time under any CPU load (rounding the steps
        # behind made a 0.6 m/s walker move at 0.61-0.73 m/s by the stamps at load 6). A
        # stall beyond MAX_CATCH_UP (a suspended process) is skipped, not replayed.
        dt = 1.0 / self.cfg.world.physics_rate
        if now - self._t_sim > MAX_CATCH_UP:
            self.skipped += now - self._t_sim - MAX_CATCH_UP
            self.last_skip = time.monotonic()
            self._t_sim = now - MAX_CATCH_UP
        with self.lock:
            while self._t_sim + dt <= now + 1e-9:
                self.world.step(dt)
                self._t_sim += dt
        stamp = rospy.Time.from_sec(self._t_sim)  # the instant the world is at
        try:
            self.publish(stamp)
        except (rospy.ROSException, ValueError):
            if not shutting_down():  # a topic closed by the shutdown is not an error
                raise

    def on_diagnostics(self, stat):
        w = self.world
        with self.lock:
            t, collided, collisions, clearance = w.t, w.collided, w.collisions, w.clearance
        recent_skip = self.last_skip is not None and time.monotonic() - self.last_skip < 5.0
        if collided:
            stat.summary(DiagnosticStatus.WARN, "the robot is touching a wall or a walker")
        elif recent_skip:
            stat.summary(DiagnosticStatus.WARN, "the clock stalled over %.1f s: %.2f s of simulated time skipped"
                         % (MAX_CATCH_UP, self.skipped))
        else:
            stat.summary(DiagnosticStatus.OK, "simulating (%s map)" % self.cfg.map_source)
        stat.add("simulated time [s]", "%.2f" % t)
        stat.add("walkers", str(len(w.walkers)))
        stat.add("contacts since the start", str(collisions))
        stat.add("clearance [m]", "%.2f" % clearance)
        stat.add("skipped clock [s]", "%.2f" % self.skipped)
        stat.add("rejected commands", str(self.reject.count))
        return stat

    def publish(self, stamp):
        cfg, w = self.cfg, self.world
        t = w.t
        if self.due["odom"].due(t):
            self.tf.sendTransform(_tf(cfg.odom_frame, cfg.base_frame, w.odom, stamp))
            for pub, cov in ((self.pub_wheel, 0.001), (self.pub_filtered, 0.0005)):
                o = Odometry()
                o.header.stamp, o.header.frame_id, o.child_frame_id = stamp, cfg.odom_frame, cfg.base_frame
                o.pose.pose.position.x, o.pose.pose.position.y = w.odom[0], w.odom[1]
                o.pose.pose.orientation = quaternion_from_yaw(w.odom[2])
                o.twist.twist.linear.x, o.twist.twist.angular.z = w.v_odom, w.w_odom
                o.pose.covariance = _diag6(cov, cov, 1e6, 1e6, 1e6, 4 * cov)
                o.twist.covariance = _diag6(cov, 1e6, 1e6, 1e6, 1e6, 4 * cov)
                pub.publish(o)
        if self.due["pose"].due(t):
            self.tf.sendTransform(_tf(cfg.map_frame, cfg.odom_frame, w.map_to_odom, stamp))
            if cfg.map_source == "cartographer":
                self.pub_pose.publish(_pose_stamped(cfg.map_frame, w.pose, stamp))
        if cfg.map_source == "rtabmap" and self.due["loc"].due(t):
            p = PoseWithCovarianceStamped()
            p.header.stamp, p.header.frame_id = stamp, cfg.map_frame
            p.pose.pose.position.x, p.pose.pose.position.y = w.pose[0], w.pose[1]
            p.pose.pose.orientation = quaternion_from_yaw(w.pose[2])
            p.pose.covariance = _diag6(0.0025, 0.0025, 1e-4, 1e-4, 1e-4, 0.001)
            self.pub_pose.publish(p)
        # RTAB-Map latches its map once (it changes only with new loop closures; a prior
        # map never does); Cartographer republishes every map_period.
        if self.due["map"].due(t) and (cfg.map_source == "cartographer" or not self._published_map):
            g = self.global_grid
            self.pub_map.publish(msg_from_grid(g.data, g.resolution, g.origin, cfg.map_frame, stamp))
            self._published_map = True
        scan_due = self.due["scan"].due(t)
        local_due = cfg.map_source == "rtabmap" and self.due["local"].due(t)
        if scan_due or local_due:
            ranges = w.scan()
            if scan_due:
                self.pub_scan.publish(self._scan_msg(ranges, stamp))
            if local_due:
                lg = local_grid(cfg.local_grid, w.laser_pose(), w.cfg.laser.angles, ranges, w.cfg.laser.range_max)
                self.pub_local.publish(msg_from_grid(lg.data, lg.resolution, lg.origin, cfg.map_frame, stamp))
        if self.due["gt"].due(t):
            self.pub_gt_pose.publish(_pose_stamped(cfg.map_frame, w.pose, stamp))
            arr = DynamicObstacleArray()
            arr.header.stamp, arr.header.frame_id = stamp, cfg.map_frame
            arr.obstacles = [obstacle_msg(o.id, o.x, o.y, o.theta, o.vx, o.vy, o.length, o.width, arr.header)
                             for o in w.obstacles().obstacles]
            self.pub_gt_walkers.publish(arr)
            self.pub_gt_collision.publish(Bool(w.collided))
            self.pub_gt_collisions.publish(UInt32(w.collisions))
            self.pub_gt_clearance.publish(Float64(w.clearance))

    def _scan_msg(self, ranges, stamp) -> LaserScan:
        lc = self.cfg.world.laser
        m = LaserScan()
        m.header.stamp, m.header.frame_id = stamp, lc.frame_id
        m.angle_min, m.angle_max = -0.5 * lc.fov, 0.5 * lc.fov
        m.angle_increment = lc.fov / (lc.beams - 1)
        m.scan_time = 1.0 / lc.rate
        m.time_increment = 0.0  # all beams at the stamp: the simulator casts them at once
        m.range_min, m.range_max = lc.range_min, lc.range_max
        m.ranges = ranges.astype(np.float32).tolist()
        return m


def _diag6(*d):
    c = [0.0] * 36
    for i, v in enumerate(d):
        c[7 * i] = float(v)
    return c


def main():
    return run("husky_sim", SimNodeConfig, SimNode)
