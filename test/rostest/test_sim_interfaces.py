#!/usr/bin/env python3
"""rostest: the simulated Husky world publishes the real stack's topics with the right
types, frames, value conventions and rates, for the map source given as ~map_source;
its collision flag fires when the robot is driven into a wall."""

import math
import time
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, Twist
from nav_msgs.msg import OccupancyGrid, Odometry
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Bool, Float64, UInt32

from npfield_ros1.msg import DynamicObstacleArray
from npfield_ros1.ros.conversions import yaw_from_quaternion as yaw
from ros_helpers import Latest


class TestSimInterfaces(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_sim_interfaces")
        cls.source = rospy.get_param("~map_source")
        cls.scan = Latest("/front/scan", LaserScan)
        cls.wheel = Latest("/husky_velocity_controller/odom", Odometry)
        cls.filtered = Latest("/odometry/filtered", Odometry)
        cls.gt_pose = Latest("/husky_sim/ground_truth/pose", PoseStamped)
        cls.gt_walkers = Latest("/husky_sim/ground_truth/walkers", DynamicObstacleArray)
        cls.collision = Latest("/husky_sim/ground_truth/collision", Bool)
        cls.collisions = Latest("/husky_sim/ground_truth/collisions", UInt32)
        cls.clearance = Latest("/husky_sim/ground_truth/min_clearance", Float64)
        cls.rejected = Latest("/husky_sim/rejected", UInt32)
        if cls.source == "cartographer":
            cls.map = Latest("/map", OccupancyGrid)
            cls.pose = Latest("/tracked_pose", PoseStamped)
        else:
            cls.pose = Latest("/rtabmap/localization_pose", PoseWithCovarianceStamped)
            cls.local = Latest("/rtabmap_local/grid_map", OccupancyGrid)
        cls.tf = tf2_ros.Buffer()
        cls.listener = tf2_ros.TransformListener(cls.tf)
        cls.cmd = rospy.Publisher("/husky_velocity_controller/cmd_vel", Twist, queue_size=1)
        assert cls.scan.wait(timeout=20.0) is not None, "the simulator did not start"

    def _gt(self):
        m = self.gt_pose.wait()
        return m.pose.position.x, m.pose.position.y, yaw(m.pose.orientation)

    def test_1_laser(self):
        m = self.scan.wait()
        self.assertEqual(m.header.frame_id, "front_laser")
        self.assertAlmostEqual(m.angle_max - m.angle_min, math.radians(270.0), places=4)
        self.assertEqual(len(m.ranges), int(round((m.angle_max - m.angle_min) / m.angle_increment)) + 1)
        r = np.asarray(m.ranges)
        fin = r[np.isfinite(r)]
        self.assertGreater(len(fin), 0.5 * len(r), "a 12 m hall is mostly within 10 m")
        self.assertTrue(np.all((fin >= m.range_min) & (fin <= m.range_max)))
        self.assertTrue(np.all(np.isposinf(r[~np.isfinite(r)])), "no return is +inf (REP 117)")
        self.assertAlmostEqual(self.scan.rate(3.0), 10.0, delta=1.5)
        laser = self.tf.lookup_transform("base_link", "front_laser", rospy.Time(0), rospy.Duration(5.0))
        self.assertAlmostEqual(laser.transform.translation.x, 0.2206, places=3)

    def test_2_odometry_and_tf_chain(self):
        for topic in (self.wheel, self.filtered):
            m = topic.wait()
            self.assertEqual((m.header.frame_id, m.child_frame_id), ("odom", "base_link"))
            self.assertTrue(all(math.isfinite(v) for v in (m.pose.pose.position.x, m.twist.twist.linear.x)))
        self.assertGreater(self.filtered.rate(2.0), 35.0)
        # map -> odom -> base_link (REP 105) composes to the true pose.
        t = self.tf.lookup_transform("map", "base_link", rospy.Time(0), rospy.Duration(5.0))
        gx, gy, gth = self._gt()
        self.assertAlmostEqual(t.transform.translation.x, gx, delta=0.02)
        self.assertAlmostEqual(t.transform.translation.y, gy, delta=0.02)
        self.assertAlmostEqual(yaw(t.transform.rotation), gth, delta=0.02)
        # Odometry starts at the odom origin while the robot starts at (2, 6) of the map:
        # map -> odom carries that offset (and later the drift).
        m2o = self.tf.lookup_transform("map", "odom", rospy.Time(0), rospy.Duration(5.0))
        self.assertAlmostEqual(m2o.transform.translation.x, 2.0, delta=0.05)
        self.assertAlmostEqual(m2o.transform.translation.y, 6.0, delta=0.05)

    def test_3_map_source(self):
        topics = dict(rospy.get_published_topics())
        gx, gy, _ = self._gt()
        if self.source == "cartographer":
            self.assertNotIn("/rtabmap/grid_map", topics, "only one map source runs")
            m = self.map.wait(timeout=5.0)
            self.assertEqual(m.header.frame_id, "map")
            self.assertAlmostEqual(m.info.resolution, 0.05, places=6)
            v = np.asarray(m.data, dtype=np.int8)
            self.assertEqual(len(v), m.info.width * m.info.height)
            self.assertTrue(np.all((v == -1) | ((v >= 0) & (v <= 100))))
            self.assertTrue(np.any(v == -1), "never-observed cells are -1")
            free, occ = v[(v >= 0) & (v < 50)], v[v >= 50]
            self.assertTrue(len(free) and len(occ))
            self.assertGreaterEqual(free.min(), 10, "values are probabilities x 100, free p >= 0.1")
            self.assertLessEqual(occ.max(), 97)
            self.assertAlmostEqual(self.map.rate(4.0), 1.0, delta=0.3, msg="republished about once per second")
            p = self.pose.wait()
            self.assertEqual(p.header.frame_id, "map")
            self.assertAlmostEqual(p.pose.position.x, gx, delta=0.02)
        else:
            self.assertNotIn("/map", topics, "only one map source runs")
            time.sleep(1.5)
            late = Latest("/rtabmap/grid_map", OccupancyGrid)  # subscribes after publication: latched
            m = late.wait(timeout=5.0)
            self.assertIsNotNone(m, "/rtabmap/grid_map is not latched")
            self.assertAlmostEqual(m.info.resolution, 0.05, places=6)
            v = np.asarray(m.data, dtype=np.int8)
            self.assertEqual(set(np.unique(v).tolist()), {-1, 0, 100}, "RTAB-Map grids are ternary")
            p = self.pose.wait(timeout=3.0)
            self.assertEqual(p.header.frame_id, "map")
            self.assertAlmostEqual(p.pose.pose.position.x, gx, delta=0.02)
            self.assertGreater(p.pose.covariance[0], 0.0)
            self.assertAlmostEqual(self.pose.rate(4.0), 1.0, delta=0.3)
            self._check_local_grid()

    def _check_local_grid(self):
        # The rolling window follows the robot and shows the walkers where they are.
        seen = 0
        for _ in range(25):
            g = self.local.wait()
            w = self.gt_walkers.wait()
            res, n = g.info.resolution, g.info.width
            side = int(round(rospy.get_param("~local_size") / 0.05))
            self.assertEqual((g.header.frame_id, n, g.info.height), ("map", side, side))
            gx, gy, _ = self._gt()
            cx, cy = g.info.origin.position.x + 0.5 * n * res, g.info.origin.position.y + 0.5 * n * res
            self.assertLess(math.hypot(cx - gx, cy - gy), 0.5, "window centred on the robot")
            v = np.asarray(g.data, dtype=np.int8).reshape(n, n)
            for o in w.obstacles:
                ox = np.mean([p.x for p in o.polygon.points])
                oy = np.mean([p.y for p in o.polygon.points])
                c0, r0 = int((ox - g.info.origin.position.x) / res), int((oy - g.info.origin.position.y) / res)
                k = int(0.45 / res)
                if 0 <= r0 < n and 0 <= c0 < n and ox < 9.5:  # walker 3 walks beyond the laser's reach
                    seen += int(np.any(v[max(0, r0 - k):r0 + k, max(0, c0 - k):c0 + k] == 100))
            time.sleep(0.2)
        self.assertGreater(seen, 5, "walkers appear in the local grid")

    def test_4_walkers_ground_truth(self):
        w = self.gt_walkers.wait()
        self.assertEqual(w.header.frame_id, "map")
        self.assertEqual(len(w.obstacles), 3)
        self.assertEqual(sorted(o.id for o in w.obstacles), [1, 2, 3])
        self.assertTrue(all(abs(o.length - 0.7) < 1e-9 and abs(o.width - 0.5) < 1e-9 for o in w.obstacles))
        self.assertGreater(self.clearance.wait().data, 0.5)

    def test_5_nan_command_dropped(self):
        before = self.rejected.wait().data
        self.cmd.publish(Twist())
        time.sleep(0.2)
        bad = Twist()
        bad.linear.x = float("nan")
        self.cmd.publish(bad)
        self.assertIsNotNone(self.rejected.wait(lambda m: m.data > before, 5.0), "NaN cmd_vel not counted")

    def test_6_collision_flag_driving_into_wall(self):
        # Reverse into the west wall, 1 m behind the rear bumper.
        self.assertFalse(self.collision.wait().data)
        t_end = time.time() + 8.0
        back = Twist()
        back.linear.x = -0.6
        while time.time() < t_end and self.collision.wait().data is False:
            self.cmd.publish(back)
            time.sleep(0.05)
        self.assertIsNotNone(self.collision.wait(lambda m: m.data, 1.0), "no collision flag against the wall")
        # The flag, the count and the clearance are published in one ground-truth cycle but
        # arrive separately: wait for that cycle's count and clearance, not the newest ones.
        self.assertIsNotNone(self.collisions.wait(lambda m: m.data >= 1, 1.0), "contact not counted")
        gx, _, _ = self._gt()
        self.assertGreater(gx - 0.5, 0.0, "the wall stops the base")
        self.assertIsNotNone(self.clearance.wait(lambda m: m.data < 0.05, 1.0), "clearance not ~0 in contact")


if __name__ == "__main__":
    rostest.rosrun("npfield_ros1", "sim_interfaces", TestSimInterfaces)
