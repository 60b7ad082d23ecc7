#!/usr/bin/env python3
"""rostest: the obstacle tracker rejects malformed maps and scans (counted on ~rejected,
logged throttled), skips NaN beams, and keeps tracking afterwards; /diagnostics says when
the scans stop and when they are back."""

import math
import time
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import OccupancyGrid
from sensor_msgs.msg import LaserScan
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from std_msgs.msg import UInt32

from npfield_ros1.msg import DynamicObstacleArray
from npfield_ros1.ros.conversions import msg_from_grid
from ros_helpers import Latest, wait_for_subscriber


def _scan(frame="front_laser", box_at=(3.0, 0.0)):
    """A 270 degree scan of an empty room with one 0.5 m wide object ahead."""
    m = LaserScan()
    m.header.stamp, m.header.frame_id = rospy.Time.now(), frame
    m.angle_min, m.angle_max, m.angle_increment = -2.35619449, 2.35619449, math.radians(0.5)
    m.range_min, m.range_max = 0.05, 10.0
    a = m.angle_min + m.angle_increment * np.arange(541)
    r = np.full(541, np.inf)
    ang = math.atan2(box_at[1], box_at[0])
    half = math.atan2(0.25, math.hypot(*box_at))
    r[np.abs(a - ang) <= half] = math.hypot(*box_at) - 0.25
    m.ranges = r.astype(np.float32).tolist()
    return m


class TestBadInput(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_bad_input")
        cls.static = tf2_ros.StaticTransformBroadcaster()
        t = TransformStamped()
        t.header.stamp, t.header.frame_id, t.child_frame_id = rospy.Time.now(), "map", "front_laser"
        t.transform.translation.x, t.transform.translation.y, t.transform.rotation.w = 1.0, 5.0, 1.0
        cls.static.sendTransform(t)
        cls.map = rospy.Publisher("/map", OccupancyGrid, queue_size=1, latch=True)
        cls.scan = rospy.Publisher("/front/scan", LaserScan, queue_size=5)
        cls.rejected = Latest("/obstacle_tracker/rejected", UInt32)
        cls.obstacles = Latest("/obstacles", DynamicObstacleArray)
        assert cls.rejected.wait(timeout=20.0) is not None, "tracker not up"
        wait_for_subscriber(cls.scan)
        grid = np.zeros((200, 200), np.int8)  # a free 10 m room, walls on the rim
        grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = 100
        cls.good_map = msg_from_grid(grid, 0.05, (0.0, 0.0), "map")

    def _count(self):
        return self.rejected.wait().data

    def _expect_rejected(self, publish, what):
        before = self._count()
        publish()
        self.assertIsNotNone(self.rejected.wait(lambda m: m.data > before, 5.0), "%s not rejected" % what)

    def test_1_bad_maps(self):
        bad = msg_from_grid(np.zeros((10, 10), np.int8), 0.05, (0, 0), "map")
        bad.data = bad.data[:-3]
        self._expect_rejected(lambda: self.map.publish(bad), "grid with data length != width x height")
        zero = msg_from_grid(np.zeros((10, 10), np.int8), 0.0, (0, 0), "map")
        self._expect_rejected(lambda: self.map.publish(zero), "grid with zero resolution")
        wrong = msg_from_grid(np.zeros((10, 10), np.int8), 0.05, (0, 0), "odom")
        self._expect_rejected(lambda: self.map.publish(wrong), "grid in an unexpected frame")
        self.map.publish(self.good_map)

    def test_2_bad_scans(self):
        self.map.publish(self.good_map)
        time.sleep(0.5)
        nan_inc = _scan()
        nan_inc.angle_increment = float("nan")
        self._expect_rejected(lambda: self.scan.publish(nan_inc), "scan with NaN angle_increment")
        short = _scan()
        short.ranges = short.ranges[:100]
        self._expect_rejected(lambda: self.scan.publish(short), "scan with too few ranges")
        # Once a transform was found (the start-up grace for the first scans is over), a scan
        # in a frame without one is counted.
        self.scan.publish(_scan())
        time.sleep(0.5)
        self._expect_rejected(lambda: self.scan.publish(_scan(frame="nowhere")), "scan in an unknown frame")

    def test_3_nan_beams_skipped_and_tracking_continues(self):
        self.map.publish(self.good_map)
        time.sleep(0.5)
        before = self._count()
        for k in range(15):
            s = _scan(box_at=(3.0 + 0.03 * k, 0.0))
            r = np.asarray(s.ranges)
            r[::7] = np.nan  # invalid beams (REP 117) are skipped, not a reason to reject the scan
            s.ranges = r.tolist()
            s.header.stamp = rospy.Time.now()
            self.scan.publish(s)
            time.sleep(0.1)
        m = self.obstacles.wait(lambda m: len(m.obstacles) == 1, 5.0)
        self.assertIsNotNone(m, "no track after bad input")
        self.assertEqual(self._count(), before, "valid scans with NaN beams were rejected")
        x = np.mean([p.x for p in m.obstacles[0].polygon.points])
        self.assertAlmostEqual(x, 1.0 + 3.4, delta=0.3)

    def test_4_old_and_out_of_order_scans_keep_the_tracks_and_the_map(self):
        self.map.publish(self.good_map)
        time.sleep(0.5)
        for k in range(12):
            s = _scan(box_at=(3.0 + 0.03 * k, 0.0))
            s.header.stamp = rospy.Time.now()
            self.scan.publish(s)
            time.sleep(0.1)
        first = self.obstacles.wait(lambda m: len(m.obstacles) == 1, 5.0)
        self.assertIsNotNone(first, "no track before the old scans")
        old = _scan(box_at=(3.4, 0.0))
        old.header.stamp = rospy.Time.now() - rospy.Duration(0.3)  # 0.3 s late: dropped, counted
        self._expect_rejected(lambda: self.scan.publish(old), "a scan 0.3 s older than the last")
        t_after = rospy.Time.now().to_sec()
        for k in range(6):  # tracking goes on with the same track
            s = _scan(box_at=(3.36 + 0.03 * k, 0.0))
            s.header.stamp = rospy.Time.now()
            self.scan.publish(s)
            time.sleep(0.1)
        same = self.obstacles.wait(lambda m: len(m.obstacles) == 1 and m.header.stamp.to_sec() >= t_after
                                   and m.obstacles[0].id == first.obstacles[0].id, 5.0)
        self.assertIsNotNone(same, "the track was lost or renumbered after a late scan")
        # A clock reset (a rosbag loop) keeps the latched static map: tracking resumes
        # without a new map message.
        jump = rospy.Time.now() - rospy.Duration(30.0)
        for k in range(15):
            s = _scan(box_at=(3.0 + 0.03 * k, 0.0))
            s.header.stamp = jump + rospy.Duration(0.1 * k)
            self.scan.publish(s)
            time.sleep(0.1)
        again = self.obstacles.wait(lambda m: len(m.obstacles) == 1 and m.header.stamp.to_sec() < jump.to_sec() + 2.0,
                                    5.0)
        self.assertIsNotNone(again, "no tracking after a clock reset: the static map was lost")


    def test_5_diagnostics_say_when_the_scans_stop(self):
        diag = Latest("/diagnostics", DiagnosticArray)

        def tracker_status(level, after=0.0):
            def ok(m):
                return m.header.stamp.to_sec() > after and any(
                    "obstacle tracker" in st.name and st.level == level for st in m.status)
            return ok

        self.map.publish(self.good_map)
        # Scans until an OK is seen (1 Hz diagnostics; under load a fixed burst can fall
        # between two updates and the OK window close before one comes).
        ok, end, k, t0 = None, time.time() + 6.0, 0, rospy.get_time()
        while ok is None and time.time() < end:
            s = _scan(box_at=(3.0 + 0.03 * (k % 10), 0.0))
            s.header.stamp = rospy.Time.now()
            self.scan.publish(s)
            k += 1
            time.sleep(0.1)
            ok = diag.wait(tracker_status(DiagnosticStatus.OK, after=t0), 0.0) if k >= 10 else None
        self.assertIsNotNone(ok, "no OK while scans arrive")
        m = diag.wait(tracker_status(DiagnosticStatus.ERROR, after=ok.header.stamp.to_sec()), 4.0)  # no scans now
        self.assertIsNotNone(m, "no ERROR after the scans stopped")
        st = [st for st in m.status if "obstacle tracker" in st.name][0]
        self.assertIn("no scan processed on /front/scan", st.message)
        t_error = m.header.stamp.to_sec()
        resumed = tracker_status(DiagnosticStatus.OK, after=t_error)
        end = time.time() + 3.0
        while time.time() < end and diag.wait(resumed, 0.05) is None:
            s = _scan(box_at=(3.3, 0.0))
            s.header.stamp = rospy.Time.now()
            self.scan.publish(s)
            time.sleep(0.1)
        self.assertIsNotNone(diag.wait(resumed, 1.5), "no OK after the scans resumed")


if __name__ == "__main__":
    rostest.rosrun("npfield_ros1", "bad_input", TestBadInput)
