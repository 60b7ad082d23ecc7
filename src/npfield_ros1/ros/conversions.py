"""Messages <-> numpy and core dataclasses, with validation: OccupancyGrid <-> GridMap,
LaserScan -> angles and ranges, boxes -> DynamicObstacle, yaw <-> quaternion."""

import math

import numpy as np
from geometry_msgs.msg import Point32, Quaternion
from nav_msgs.msg import OccupancyGrid
from sensor_msgs.msg import LaserScan

from npfield_ros1.geometry import MovingObstacle
from npfield_ros1.maps import GridMap
from npfield_ros1.msg import DynamicObstacle
from npfield_ros1.ros.errors import RosInterfaceError


def grid_from_msg(msg: OccupancyGrid, topic: str = "map") -> GridMap:
    """Validate and convert; raises RosInterfaceError naming ``topic`` on malformed input."""
    info = msg.info
    w, h = int(info.width), int(info.height)
    if w <= 0 or h <= 0:
        raise RosInterfaceError("%s: empty grid (%d x %d)" % (topic, w, h))
    if len(msg.data) != w * h:
        raise RosInterfaceError("%s: data length %d != width x height = %d" % (topic, len(msg.data), w * h))
    res = float(info.resolution)
    if not (math.isfinite(res) and res > 0):
        raise RosInterfaceError("%s: resolution must be positive, got %r" % (topic, res))
    o = info.origin
    q = o.orientation
    if not all(math.isfinite(v) for v in (o.position.x, o.position.y, q.x, q.y, q.z, q.w)):
        raise RosInterfaceError("%s: origin is not finite" % topic)
    if abs(math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w) - 1.0) > 1e-3:
        raise RosInterfaceError("%s: origin orientation is not a unit quaternion (%.3g, %.3g, %.3g, %.3g)"
                                % (topic, q.x, q.y, q.z, q.w))
    yaw = _yaw(q)
    if abs(yaw) > 1e-6:
        raise RosInterfaceError("%s: rotated grid origins (yaw %.3f) are not supported" % (topic, yaw))
    data = np.frombuffer(bytes(bytearray(np.asarray(msg.data, dtype=np.int8).tobytes())), dtype=np.int8)
    data = data.reshape(h, w)
    if np.any((data > 100) | (data < -1)):
        raise RosInterfaceError("%s: cell values must lie in 0..100 or be -1" % topic)
    return GridMap(data.copy(), res, (o.position.x, o.position.y), msg.header.frame_id or "map")


def msg_from_grid(values: np.ndarray, resolution: float, origin, frame_id: str, stamp=None) -> OccupancyGrid:
    """(H, W) int8 values (row = y) into an OccupancyGrid."""
    msg = OccupancyGrid()
    msg.header.frame_id = frame_id
    if stamp is not None:
        msg.header.stamp = stamp
    msg.info.resolution = float(resolution)
    msg.info.height, msg.info.width = int(values.shape[0]), int(values.shape[1])
    msg.info.origin.position.x, msg.info.origin.position.y = float(origin[0]), float(origin[1])
    msg.info.origin.orientation.w = 1.0
    msg.data = np.asarray(values, dtype=np.int8).ravel().tolist()
    return msg


def quaternion_from_yaw(yaw: float) -> Quaternion:
    return Quaternion(0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw))


def _yaw(q) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def yaw_from_quaternion(q, where: str = "orientation") -> float:
    vals = (q.x, q.y, q.z, q.w)
    if not all(math.isfinite(v) for v in vals) or sum(v * v for v in vals) < 1e-12:
        raise RosInterfaceError("%s: quaternion is not finite or has zero norm" % where)
    return _yaw(q)


def pose_from_transform(tf):
    """((x, y, yaw), z) of a geometry_msgs/TransformStamped, the child frame in the parent;
    raises RosInterfaceError naming both frames when it is not finite."""
    t = tf.transform.translation
    where = "transform %s -> %s" % (tf.header.frame_id, tf.child_frame_id)
    yaw = yaw_from_quaternion(tf.transform.rotation, where)
    if not all(math.isfinite(v) for v in (t.x, t.y, t.z)):
        raise RosInterfaceError("%s is not finite" % where)
    return (t.x, t.y, yaw), t.z


def obstacle_msg(obstacle_id: int, x: float, y: float, yaw: float, vx: float, vy: float, length: float,
                 width: float, header, covariance=None) -> DynamicObstacle:
    """A box obstacle (centre, yaw of the length axis, velocity in the header's frame)."""
    m = DynamicObstacle()
    m.header = header
    m.id = int(obstacle_id)
    c, s = math.cos(yaw), math.sin(yaw)
    hl, hw = 0.5 * length, 0.5 * width
    m.polygon.points = [Point32(x + c * px - s * py, y + s * px + c * py, 0.0)
                        for px, py in ((hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw))]
    m.radius = math.hypot(hl, hw)
    m.orientation = quaternion_from_yaw(yaw)
    m.velocities.twist.linear.x, m.velocities.twist.linear.y = vx, vy
    if covariance is not None:
        cov = [0.0] * 36
        cov[0], cov[1], cov[6], cov[7] = (float(covariance[0, 0]), float(covariance[0, 1]),
                                          float(covariance[1, 0]), float(covariance[1, 1]))
        m.velocities.covariance = cov
    m.length, m.width = float(length), float(width)
    return m


def obstacle_from_msg(o: DynamicObstacle, topic: str = "obstacles", stamp=None) -> MovingObstacle:
    """The box of one DynamicObstacle in its header's frame (centre = mean of the outline);
    raises RosInterfaceError for an empty outline, non-finite values or no size. ``stamp``:
    the array's stamp [s]; an obstacle stamped earlier (the tracker's last measurement of a
    coasting track) has been unseen for the difference."""
    if not o.polygon.points:
        raise RosInterfaceError("%s: obstacle %d has an empty polygon" % (topic, o.id))
    cx = float(np.mean([p.x for p in o.polygon.points]))
    cy = float(np.mean([p.y for p in o.polygon.points]))
    yaw = yaw_from_quaternion(o.orientation, "%s: obstacle %d orientation" % (topic, o.id))
    vx, vy = float(o.velocities.twist.linear.x), float(o.velocities.twist.linear.y)
    if not all(math.isfinite(v) for v in (cx, cy, vx, vy, o.length, o.width)) or o.length <= 0 or o.width <= 0:
        raise RosInterfaceError("%s: obstacle %d is not finite or has no size" % (topic, o.id))
    unseen = 0.0
    if stamp is not None and not o.header.stamp.is_zero():
        unseen = max(0.0, float(stamp) - o.header.stamp.to_sec())
    return MovingObstacle(cx, cy, yaw, vx, vy, float(o.length), float(o.width), int(o.id), unseen)


def scan_from_msg(msg: LaserScan, topic: str = "scan", keep_inf: bool = False):
    """Validate a LaserScan; returns (angles (B,) [rad, laser frame], ranges (B,) [m] with
    beams outside [range_min, range_max] or non-finite set to NaN). Raises
    RosInterfaceError naming ``topic`` for a scan that cannot be interpreted. ``keep_inf``
    keeps +inf beams as +inf."""
    if not msg.header.frame_id:
        raise RosInterfaceError("%s: empty header.frame_id" % topic)
    head = (msg.angle_min, msg.angle_max, msg.angle_increment, msg.range_min, msg.range_max)
    if not all(math.isfinite(v) for v in head) or msg.angle_increment == 0:
        raise RosInterfaceError("%s: angle_min/max/increment and range_min/max must be finite, increment non-zero" % topic)
    n = len(msg.ranges)
    expected = int(round((msg.angle_max - msg.angle_min) / msg.angle_increment)) + 1
    if n == 0 or abs(n - expected) > 1:
        raise RosInterfaceError("%s: %d ranges, but the angles give %d beams" % (topic, n, expected))
    ranges = np.asarray(msg.ranges, dtype=np.float64)
    angles = msg.angle_min + msg.angle_increment * np.arange(n)
    ok = np.isfinite(ranges) & (ranges >= msg.range_min) & (ranges <= msg.range_max)
    if keep_inf:  # REP 117: +inf is "nothing within range", which a costmap may clear through
        ok |= np.isposinf(ranges)
    return angles, np.where(ok, ranges, np.nan)
