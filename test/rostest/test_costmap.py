#!/usr/bin/env python3
"""rostest: the local costmap on the simulated world (either SLAM interface: ``~map_topic``
is the static map the walls are checked against)."""

import math
import time
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PolygonStamped, TransformStamped
from map_msgs.msg import OccupancyGridUpdate
from nav_msgs.msg import OccupancyGrid

from npfield_ros1.costmap import CostmapTopicPair
from npfield_ros1.msg import DynamicObstacleArray
from ros_helpers import Latest

LOCAL = "/move_base/local_costmap"


def _values(msg):
    return np.asarray(msg.data, np.int8).reshape(msg.info.height, msg.info.width)


class TestCostmap(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_costmap")
        cls.buffer = tf2_ros.Buffer()
        cls.listener = tf2_ros.TransformListener(cls.buffer)
        cls.full = Latest(LOCAL + "/costmap", OccupancyGrid)
        cls.updates = Latest(LOCAL + "/costmap_updates", OccupancyGridUpdate)
        cls.walkers = Latest("/husky_sim/ground_truth/walkers", DynamicObstacleArray)
        cls.map = Latest(rospy.get_param("~map_topic", "/map"), OccupancyGrid)
        cls.diag = Latest("/diagnostics", DiagnosticArray)
        cls.glob = Latest("/move_base/global_costmap/costmap", OccupancyGrid)
        assert cls.full.wait(timeout=40.0) is not None, "no %s/costmap" % LOCAL
        assert cls.map.wait(timeout=10.0) is not None

    def _in_map(self, msg):
        """Map-frame centres (H, W, 2) of the costmap's cells (global frame odom)."""
        tf = self.buffer.lookup_transform("map", msg.header.frame_id, rospy.Time(0), rospy.Duration(2.0))
        t, q = tf.transform.translation, tf.transform.rotation
        yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
        h, w, r = msg.info.height, msg.info.width, msg.info.resolution
        xs = msg.info.origin.position.x + (np.arange(w) + 0.5) * r
        ys = msg.info.origin.position.y + (np.arange(h) + 0.5) * r
        gx, gy = np.meshgrid(xs, ys)
        c, s = math.cos(yaw), math.sin(yaw)
        return np.stack([t.x + c * gx - s * gy, t.y + s * gx + c * gy], -1)

    def _current(self):
        """The newest full grid with the updates since applied: (values, full message)."""
        msg = self.full.wait(lambda m: True, timeout=5.0)
        pair = CostmapTopicPair()
        pair.on_costmap(_values(msg), msg.info.resolution, (msg.info.origin.position.x, msg.info.origin.position.y))
        for u in [u for u in list(self.updates.msgs) if u.header.stamp > msg.header.stamp]:
            pair.on_update(u.x, u.y, u.width, u.height, np.asarray(u.data, np.int8))
        return pair.values, msg

    def test_walls_and_walkers_without_trails(self):
        m = self.map.msgs[-1]
        mv = _values(m)
        seen, found, stray_max, last_stray = 0, 0, 0, set()
        t_end = time.time() + 12.0
        while time.time() < t_end:  # the walkers cross the laser's view several times
            time.sleep(0.7)
            vals, msg = self._current()
            centres = self._in_map(msg)
            col = np.floor((centres[..., 0] - m.info.origin.position.x) / m.info.resolution).astype(int)
            row = np.floor((centres[..., 1] - m.info.origin.position.y) / m.info.resolution).astype(int)
            inside = (row >= 0) & (row < mv.shape[0]) & (col >= 0) & (col < mv.shape[1])
            wall = np.zeros(vals.shape, bool)
            wall[inside] = mv[row[inside], col[inside]] >= 65
            lethal = vals == 100
            self.assertGreater(wall.sum(), 100)
            self.assertGreater(lethal[wall].mean(), 0.95, "walls of the map missing from the local costmap")
            g = self.walkers.wait(timeout=2.0)
            walkers = np.array([[np.mean([p.x for p in o.polygon.points]), np.mean([p.y for p in o.polygon.points])]
                                for o in g.obstacles])
            pts = centres[lethal]
            lo, hi = centres[0, 0] + 0.5, centres[-1, -1] - 0.5
            for cx, cy in walkers:
                if min(cx, cy, 12.0 - cx, 12.0 - cy) > 1.5 and lo[0] < cx < hi[0] and lo[1] < cy < hi[1]:
                    seen += 1  # a walker in the window, away from the walls: lethal where it is (the tracker's lag)
                    found += np.hypot(*(pts - [cx, cy]).T).min() < 0.45
            # No trail: lethal cells are walls' or near a walker's current position. A trail is
            # marks left behind, so it stays where it is: cells stray in two snapshots running
            # count (a track lagging a walker's turn is a blob that moves on with the next scans).
            far = lethal & ~wall
            stray_cells = set()
            if far.any():
                fp = centres[far]
                wc = centres[wall][:: max(1, wall.sum() // 400)]
                d_w = np.min([np.hypot(*(fp - c).T) for c in wc], axis=0)
                d_k = np.min([np.hypot(*(fp - c).T) for c in walkers], axis=0)
                stray = (d_w > 0.3) & (d_k > 0.8)
                stray_cells = set(zip(row[far][stray].tolist(), col[far][stray].tolist()))
            kept = stray_cells & last_stray
            last_stray = stray_cells
            if len(kept) > stray_max:
                stray_max = len(kept)
                stray_at = (np.mean(sorted(kept), 0) * m.info.resolution, walkers.round(2).tolist())
        where = ("%d cells, around (y, x) %s m from the map origin; walkers at %s" % ((stray_max,) + stray_at)
                 if stray_max else "none")
        rospy.loginfo("costmap: lethal cells kept away from walls and walkers: %s" % where)
        self.assertGreater(seen, 3, "no walker in the local window during the test")
        self.assertGreaterEqual(found / seen, 0.8, "walkers missing from the local costmap (%d of %d)" % (seen - found, seen))
        self.assertLess(stray_max, 10, "lethal cells away from walls and walkers, kept: a trail (%s)" % where)

    def test_updates_reassemble_to_the_full_costmap(self):
        """Full grids and updates, applied in arrival order, give the grid that a new
        subscriber is sent (costmap_2d sends it the last published grid)."""
        t0 = time.time()
        time.sleep(10.0)  # the walkers move through the window: updates
        again = Latest(LOCAL + "/costmap", OccupancyGrid)
        m = again.wait(timeout=5.0)
        self.assertIsNotNone(m)
        time.sleep(1.5)  # the update published with that grid may arrive after it
        events = sorted([(t, 0, x) for x, t in zip(list(self.full.msgs), list(self.full.times))]
                        + [(t, 1, x) for x, t in zip(list(self.updates.msgs), list(self.updates.times))],
                        key=lambda e: (e[0], e[1]))
        pair, states, n_updates = CostmapTopicPair(), [], 0
        for t, kind, x in events:
            if kind == 0:
                pair.on_costmap(_values(x), x.info.resolution, (0.0, 0.0))
            elif pair.ready:
                pair.on_update(x.x, x.y, x.width, x.height, np.asarray(x.data, np.int8))
                n_updates += t >= t0
            if pair.ready:
                states.append(pair.values.copy())
        self.assertGreater(n_updates, 0, "no costmap_updates while the walkers move")
        full = _values(m)
        self.assertTrue(any(np.array_equal(full, s) for s in states[-8:]),
                        "the full costmap differs from the updates applied to the previous one")

    def test_footprint_and_diagnostics(self):
        fp = rospy.wait_for_message(LOCAL + "/footprint", PolygonStamped, timeout=5.0)
        self.assertEqual(len(fp.polygon.points), 4)
        ok = self.diag.wait(lambda a: any(s.name.endswith("local_costmap: costmap") and s.level == DiagnosticStatus.OK
                                          for s in a.status), timeout=10.0)
        self.assertIsNotNone(ok, "local_costmap does not report OK on /diagnostics")

    def test_global_costmap_covers_the_map(self):
        m = self.map.msgs[-1]
        # Until the static map arrives the global costmap has its configured size; then the map's.
        g = self.glob.wait(lambda c: (c.info.width, c.info.height) == (m.info.width, m.info.height), timeout=20.0)
        self.assertIsNotNone(g, "the global costmap never took the static map's size")
        self.assertEqual(g.header.frame_id, "map")

        def covers(c):  # every wall of a map it was given lethal (the map grows as the robot sees)
            v = _values(c)
            return any(_values(mm).shape == v.shape and np.all(v[_values(mm) >= 65] == 100) for mm in list(self.map.msgs))
        g = self.glob.wait(covers, timeout=20.0)
        self.assertIsNotNone(g, "no global costmap marks every wall of a map it was given as lethal")
        v = _values(g)
        self.assertTrue(np.any((v > 0) & (v < 99)))  # inflated around them

    def test_malformed_input_is_rejected_and_counted(self):
        from sensor_msgs.msg import LaserScan
        from std_msgs.msg import UInt32

        rej = Latest(LOCAL + "/rejected", UInt32)
        first = rej.wait(timeout=5.0)
        self.assertIsNotNone(first)
        map_topic = rospy.get_param("~map_topic", "/map")
        pub_u = rospy.Publisher(map_topic + "_updates", OccupancyGridUpdate, queue_size=1, latch=True)
        pub_s = rospy.Publisher("/front/scan", LaserScan, queue_size=1)
        time.sleep(1.0)
        bad_scan = LaserScan()
        bad_scan.header.frame_id, bad_scan.header.stamp = "front_laser", rospy.Time.now()
        bad_scan.angle_min, bad_scan.angle_max, bad_scan.angle_increment = -1.0, 1.0, 0.01
        bad_scan.range_min, bad_scan.range_max = 0.05, 10.0
        bad_scan.ranges = [1.0] * 7  # 201 beams by the angles
        bad_rate = LaserScan()
        bad_rate.header, bad_rate.ranges = bad_scan.header, [1.0] * 201
        bad_rate.angle_min, bad_rate.angle_max, bad_rate.angle_increment = -1.0, 1.0, float("nan")
        bad_rate.range_min, bad_rate.range_max = 0.05, 10.0
        want = first.data + (3 if map_topic == "/map" else 2)
        # Publish until counted: a message sent before the subscriber's connection is up is lost
        # by design in ROS 1, so one publish can vanish on a loaded machine.
        got, end = None, time.time() + 10.0
        while got is None and time.time() < end:
            for m in (bad_scan, bad_rate):
                m.header.stamp = rospy.Time.now()
                pub_s.publish(m)
                time.sleep(0.1)
            if map_topic == "/map":  # Cartographer's map takes updates; RTAB-Map's is latched once
                pub_u.publish(OccupancyGridUpdate(x=10_000, y=0, width=2, height=1, data=[0, 0]))
            got = rej.wait(lambda m: m.data >= want, timeout=0.5)
        self.assertIsNotNone(got, "malformed input not counted")
        # The node is alive and still publishing.
        self.assertIsNotNone(rospy.wait_for_message(LOCAL + "/footprint", PolygonStamped, timeout=5.0))

    def test_stale_transform_is_reported(self):
        br = tf2_ros.TransformBroadcaster()
        t_end = time.time() + 1.0
        while time.time() < t_end:  # the base frame is published for a second, then stops
            tf = TransformStamped()
            tf.header.stamp, tf.header.frame_id, tf.child_frame_id = rospy.Time.now(), "odom", "test_base"
            tf.transform.rotation.w = 1.0
            br.sendTransform(tf)
            time.sleep(0.05)
        st = self.diag.wait(lambda a: any(s.name.endswith("stale_costmap: costmap") and s.level == DiagnosticStatus.ERROR
                                          and "stale transform" in s.message for s in a.status), timeout=10.0)
        self.assertIsNotNone(st, "a stale robot transform is not reported on /diagnostics")


if __name__ == "__main__":
    rostest.rosrun("npfield_ros1", "costmap", TestCostmap)
