"""costmap node: one costmap_2d-compatible costmap (run it as ``global_costmap`` or
``local_costmap`` in move_base's namespace; its private namespace holds costmap_2d's
parameters, e.g. Husky's ``costmap_common.yaml`` plus ``costmap_local.yaml``).

In: the static layer's map topic (nav_msgs/OccupancyGrid) and ``<map_topic>_updates``
(map_msgs/OccupancyGridUpdate) with ``subscribe_to_updates``, or none with the layer's
``octomap_file`` (the OctoMap's band of the costmap's footprint, read at start); each obstacle source's topic
(sensor_msgs/LaserScan, or nav_msgs/OccupancyGrid for RTAB-Map's local grid); the dynamic
layer's ``obstacles`` (npfield_ros1/DynamicObstacleArray); TF ``global_frame <-
robot_base_frame`` and ``global_frame <-`` each sensor's frame.
Out: ``~costmap`` (nav_msgs/OccupancyGrid, costmap_2d's translated costs),
``~costmap_updates`` (map_msgs/OccupancyGridUpdate, the changed box), ``~footprint``
(geometry_msgs/PolygonStamped), ``/diagnostics``, ``~rejected`` (std_msgs/UInt32).
Service: ``~clear_costmap`` (std_srvs/Empty) forgets the observations.
"""

import threading

import cv2
import numpy as np
import rospy
import tf2_ros
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Point32, PolygonStamped
from map_msgs.msg import OccupancyGridUpdate
from nav_msgs.msg import OccupancyGrid
from sensor_msgs.msg import LaserScan
from std_srvs.srv import Empty, EmptyResponse

from npfield_ros1.config import ConfigError
from npfield_ros1.costmap import CostmapError, LayeredCostmap
from npfield_ros1.costmap.layers.dynamic import DynamicObstacleLayer
from npfield_ros1.costmap.layers.obstacle import ObstacleLayer
from npfield_ros1.costmap.layers.static import StaticLayer
from npfield_ros1.geometry import transform_points
from npfield_ros1.maps import MapError
from npfield_ros1.msg import DynamicObstacleArray
from npfield_ros1.ros.conversions import grid_from_msg, obstacle_from_msg, pose_from_transform, scan_from_msg
from npfield_ros1.ros.errors import RosInterfaceError
from npfield_ros1.ros.node import Rejections, TransformWait, diagnostics, publish

INPUT_ERRORS = (RosInterfaceError, CostmapError, MapError, tf2_ros.TransformException, ValueError, cv2.error)


def move_base_topic(name: str) -> str:
    """A layer's topic resolved as costmap_2d resolves it inside move_base: relative names
    in the namespace of move_base (this node's namespace's parent), so Husky's
    ``topic: front/scan`` is ``/front/scan`` for ``/move_base/local_costmap``."""
    if name.startswith(("/", "~")):
        return name
    parent = rospy.get_namespace().rstrip("/").rsplit("/", 1)[0]
    return "%s/%s" % (parent, name)


class CostmapNode:
    def __init__(self, params: dict):
        self.name = rospy.get_name()
        self.costmap = LayeredCostmap(params, name=self.name)
        self.cfg = c = self.costmap.cfg
        self.lock = threading.Lock()
        self.buffer = tf2_ros.Buffer(rospy.Duration(10.0))
        self.listener = tf2_ros.TransformListener(self.buffer)
        self.rejections = Rejections(self.name.split("/")[-1])
        self.tf_wait = TransformWait(self.name)  # the first observations may come before their transform
        # Not latched: as costmap_2d, a new subscriber is sent the last grid by the listener
        # (a latched copy would be the first grid ever published, older than the updates).
        self.pub_costmap = rospy.Publisher("~costmap", OccupancyGrid, queue_size=1,
                                           subscriber_listener=_NewSubscriber(self))
        self.pub_updates = rospy.Publisher("~costmap_updates", OccupancyGridUpdate, queue_size=1)
        self.pub_footprint = rospy.Publisher("~footprint", PolygonStamped, queue_size=1)
        self.subs = []
        self.stale_inputs = {}  # source -> message: observations refused as too old
        self.last_pose_stamp = None
        self.status = ("starting", DiagnosticStatus.WARN)
        for layer in self.costmap.layers:
            if isinstance(layer, StaticLayer) and layer.cfg.octomap_file:
                rospy.loginfo("%s: %s: the static map is %s, %d x %d cells (no map topic)" % (
                    self.name, layer.name, layer.cfg.octomap_file, layer.map.shape[1], layer.map.shape[0]))
            elif isinstance(layer, StaticLayer):
                self.subs.append(rospy.Subscriber(move_base_topic(layer.cfg.map_topic), OccupancyGrid, self.on_map, layer, queue_size=1))
                if layer.cfg.subscribe_to_updates:
                    self.subs.append(rospy.Subscriber(move_base_topic(layer.cfg.map_topic + "_updates"), OccupancyGridUpdate,
                                                      self.on_map_update, layer, queue_size=10))
            elif isinstance(layer, ObstacleLayer):
                for sname, src in layer.cfg.sources.items():
                    cls, cb = (LaserScan, self.on_scan) if src.data_type == "LaserScan" else (OccupancyGrid, self.on_grid)
                    self.subs.append(rospy.Subscriber(move_base_topic(src.topic), cls, cb, (layer, sname), queue_size=1))
            elif isinstance(layer, DynamicObstacleLayer):
                self.subs.append(rospy.Subscriber(move_base_topic(layer.cfg.topic), DynamicObstacleArray, self.on_obstacles, layer,
                                                  queue_size=1))
        self.srv = rospy.Service("~clear_costmap", Empty, self.on_clear)
        self.diag, self.diag_timer = diagnostics(self.name, "costmap", self.on_diagnostics)
        self.timer = rospy.Timer(rospy.Duration(1.0 / max(c.update_frequency, 1e-3)), self.on_update)
        self.pub_timer = (rospy.Timer(rospy.Duration(1.0 / c.publish_frequency), self.on_publish)
                          if c.publish_frequency > 0 else None)

    # -- inputs ----------------------------------------------------------------------------
    def _reject(self, what, exc):
        if isinstance(exc, tf2_ros.TransformException) and self.tf_wait.tolerated(exc):
            return
        self.rejections("rejected %s: %s" % (what, exc))

    def _lookup(self, frame, stamp):
        tf = self.buffer.lookup_transform(self.cfg.global_frame, frame, stamp, rospy.Duration(0.1))
        self.tf_wait.succeeded()
        return pose_from_transform(tf)

    def _too_old(self, topic, stamp) -> bool:
        age = (rospy.Time.now() - stamp).to_sec()
        if stamp.to_sec() > 0 and age > self.cfg.transform_tolerance:
            self.stale_inputs[topic] = "%.2f s old" % age
            return True
        self.stale_inputs.pop(topic, None)
        return False

    def on_map(self, msg, layer):
        topic = layer.cfg.map_topic
        try:
            grid = grid_from_msg(msg, topic)
            with self.lock:
                layer.set_map(grid)
        except INPUT_ERRORS as exc:
            self._reject("map on %s" % topic, exc)

    def on_map_update(self, msg, layer):
        try:
            with self.lock:
                layer.apply_update(int(msg.x), int(msg.y), int(msg.width), int(msg.height),
                                   np.frombuffer(bytes(bytearray(np.asarray(msg.data, np.int8).tobytes())), np.int8))
        except INPUT_ERRORS as exc:
            self._reject("map update on %s_updates" % layer.cfg.map_topic, exc)

    def on_scan(self, msg, arg):
        layer, sname = arg
        src = layer.cfg.sources[sname]
        try:
            angles, ranges = scan_from_msg(msg, src.topic, keep_inf=True)
            if self._too_old(src.topic, msg.header.stamp):
                return  # an observation older than the tolerance is not applied
            pose, z = self._lookup(src.sensor_frame or msg.header.frame_id, msg.header.stamp)
            with self.lock:
                layer.add_scan(sname, msg.header.stamp.to_sec(), pose, angles, ranges, msg.range_min, msg.range_max, z)
        except INPUT_ERRORS as exc:
            self._reject("scan on %s" % src.topic, exc)

    def on_grid(self, msg, arg):
        layer, sname = arg
        src = layer.cfg.sources[sname]
        try:
            grid = grid_from_msg(msg, src.topic)
            if self._too_old(src.topic, msg.header.stamp):
                return
            pose, _ = self._lookup(msg.header.frame_id, msg.header.stamp)
            with self.lock:
                layer.add_grid(sname, msg.header.stamp.to_sec(), grid, pose)
        except INPUT_ERRORS as exc:
            self._reject("grid on %s" % src.topic, exc)

    def on_obstacles(self, msg, layer):
        try:
            if msg.obstacles and not msg.header.frame_id:
                raise RosInterfaceError("%s: empty header.frame_id" % layer.cfg.topic)
            pose, _ = self._lookup(msg.header.frame_id, msg.header.stamp) if msg.obstacles else ((0, 0, 0), 0)
            obs = []
            for m in msg.obstacles:
                o = obstacle_from_msg(m, layer.cfg.topic)
                if not m.header.stamp.is_zero() and (msg.header.stamp - m.header.stamp).to_sec() > layer.cfg.max_unseen:
                    continue  # a coasting track: a prediction, not a measurement
                obs.append(o.transformed(pose))
            with self.lock:
                layer.set_obstacles(obs, msg.header.stamp.to_sec())
        except INPUT_ERRORS as exc:
            self._reject("obstacles on %s" % layer.cfg.topic, exc)

    def on_clear(self, _req):
        with self.lock:
            self.costmap.clear()
        return EmptyResponse()

    # -- the update and publication cycle --------------------------------------------------
    def on_update(self, _event):
        now = rospy.Time.now()
        try:
            tf = self.buffer.lookup_transform(self.cfg.global_frame, self.cfg.robot_base_frame, rospy.Time(0))
            pose, _ = pose_from_transform(tf)
        except INPUT_ERRORS as exc:
            self.status = ("no transform %s <- %s: %s" % (self.cfg.global_frame, self.cfg.robot_base_frame, exc),
                           DiagnosticStatus.ERROR)
            return
        age = (now - tf.header.stamp).to_sec()
        if age > self.cfg.transform_tolerance:
            self.status = ("stale transform %s <- %s: %.2f s old (tolerance %.2f s)" % (
                self.cfg.global_frame, self.cfg.robot_base_frame, age, self.cfg.transform_tolerance), DiagnosticStatus.ERROR)
            return  # a stale robot pose is not applied
        with self.lock:
            for layer in self.costmap.layers_of(StaticLayer):
                # grid_from_msg names a map after its header's frame.
                frame = layer.map.name if layer.map is not None else self.cfg.global_frame
                if frame != self.cfg.global_frame:
                    try:
                        layer.set_transform(self._lookup(frame, rospy.Time(0))[0])
                    except INPUT_ERRORS as exc:
                        self.status = ("no transform %s <- %s: %s" % (self.cfg.global_frame, frame, exc),
                                       DiagnosticStatus.ERROR)
                        return
            self.costmap.update(pose, now.to_sec())
        stale = self.costmap.stale(now.to_sec()) + ["%s (%s)" % (t, m) for t, m in self.stale_inputs.items()]
        self.status = (("stale: " + ", ".join(stale)) if stale else "ok",
                       DiagnosticStatus.WARN if stale else DiagnosticStatus.OK)
        fp = transform_points(self.costmap.footprint, pose)
        msg = PolygonStamped()
        msg.header.stamp, msg.header.frame_id = now, self.cfg.global_frame
        msg.polygon.points = [Point32(float(x), float(y), 0.0) for x, y in fp]
        publish(self.pub_footprint, msg)

    def _full_msg(self, values, stamp):
        m = self.costmap.master
        msg = OccupancyGrid()
        msg.header.stamp, msg.header.frame_id = stamp, self.cfg.global_frame
        msg.info.map_load_time = stamp
        msg.info.resolution = m.resolution
        msg.info.height, msg.info.width = m.shape
        msg.info.origin.position.x, msg.info.origin.position.y = float(m.origin[0]), float(m.origin[1])
        msg.info.origin.orientation.w = 1.0
        msg.data = values.ravel().tolist()
        return msg

    def on_publish(self, _event):
        stamp = rospy.Time.now()
        with self.lock:
            if self.costmap.updates == 0:
                return
            pub = self.costmap.publication()
        if pub is None:
            return
        if pub[0] == "full":
            publish(self.pub_costmap, self._full_msg(pub[1], stamp))
        else:
            _, x, y, w, h, vals = pub
            msg = OccupancyGridUpdate()
            msg.header.stamp, msg.header.frame_id = stamp, self.cfg.global_frame
            msg.x, msg.y, msg.width, msg.height = x, y, w, h
            msg.data = vals.ravel().tolist()
            publish(self.pub_updates, msg)

    def send_full(self, peer_publish):
        """A new subscriber gets the last published grid at once, as costmap_2d sends it."""
        with self.lock:
            last = self.costmap.last_published()
        if last is not None:
            peer_publish(self._full_msg(last, rospy.Time.now()))

    def on_diagnostics(self, stat):
        message, level = self.status
        stat.summary(level, message)
        stat.add("updates", str(self.costmap.updates))
        stat.add("rejected inputs", str(self.rejections.count))
        stat.add("size [cells]", "%d x %d" % self.costmap.master.shape[::-1])
        stat.add("layers", " ".join(l.name for l in self.costmap.layers))
        return stat


class _NewSubscriber(rospy.SubscribeListener):
    def __init__(self, node):
        super().__init__()
        self.node = node

    def peer_subscribe(self, topic_name, topic_publish, peer_publish):
        self.node.send_full(peer_publish)


def main():
    rospy.init_node("costmap")
    try:
        node = CostmapNode(rospy.get_param("~", {}))
    except (ConfigError, CostmapError) as exc:
        rospy.logfatal("%s: %s" % (rospy.get_name(), exc))
        raise SystemExit(2)
    rospy.spin()
    return node
