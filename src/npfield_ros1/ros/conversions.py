"""nav_msgs/OccupancyGrid <-> npfield_ros1.maps.GridMap, with validation."""

import math

import numpy as np
from nav_msgs.msg import OccupancyGrid

from npfield_ros1.maps import GridMap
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
    yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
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
