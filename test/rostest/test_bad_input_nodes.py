#!/usr/bin/env python3
"""rostest: bad input into reference_potential, the shim, the simulator, a local costmap and
the navigation node (the tracker's own cases are in test_bad_input.py): each refuses and
counts it (``~rejected``, /diagnostics) and goes on working; each is killed once and comes
back (roslaunch respawns it) working, with no rejection counted while its first transforms
arrive."""

import math
import threading
import time
import unittest

import actionlib
import numpy as np
import rosnode
import rospy
import rostest
import tf2_ros
from actionlib_msgs.msg import GoalStatus
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import TransformStamped, Twist, Vector3
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from nav_msgs.msg import OccupancyGrid, Odometry
from sensor_msgs.msg import LaserScan
from std_msgs.msg import UInt32

from npfield_ros1.msg import DynamicObstacleArray
from npfield_ros1.ros.conversions import msg_from_grid, obstacle_msg
from ros_helpers import Latest

RESPAWN_TIMEOUT = 40.0  # s: roslaunch's 1 s delay plus a node's start (imports) on a loaded machine


def _twist(v, w):
    return Twist(linear=Vector3(v, 0.0, 0.0), angular=Vector3(0.0, 0.0, w))


def _room(res=0.05, frame="map"):
    grid = np.zeros((60, 80), np.int8)  # a 3 m x 4 m room at 0.05 m, a wall in it
    grid[:, 40:44] = 100
    return msg_from_grid(grid, res, (0.0, 0.0), frame, rospy.Time.now())


class TestBadInputNodes(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_bad_input_nodes")
        cls.diag = Latest("/diagnostics", DiagnosticArray)
        # The navigation node's robot: a base frame in map, at 20 Hz (its stale-tf check).
        cls.tf = tf2_ros.TransformBroadcaster()
        cls.stop = threading.Event()
        threading.Thread(target=cls._broadcast, daemon=True).start()

    @classmethod
    def tearDownClass(cls):
        cls.stop.set()

    @classmethod
    def _broadcast(cls):
        while not cls.stop.is_set() and not rospy.is_shutdown():
            t = TransformStamped()
            t.header.stamp, t.header.frame_id, t.child_frame_id = rospy.Time.now(), "map", "bi_base"
            t.transform.translation.x, t.transform.translation.y, t.transform.rotation.w = 1.0, 1.0, 1.0
            try:
                cls.tf.sendTransform(t)
            except rospy.ROSException:
                return
            time.sleep(0.05)

    # -- helpers ------------------------------------------------------------------------------
    def _status(self, suffix, pred=lambda st: True, after=0.0, timeout=5.0):
        """The newest /diagnostics status whose name ends in ``suffix`` and satisfies ``pred``,
        published after ROS time ``after``."""
        def ok(a):
            return a.header.stamp.to_sec() > after and any(st.name.endswith(suffix) and pred(st) for st in a.status)

        arr = self.diag.wait(ok, timeout)
        return None if arr is None else [st for st in arr.status if st.name.endswith(suffix) and pred(st)][0]

    def _expect_counted(self, rejected, publish, what, timeout=5.0):
        before = rejected.wait(timeout=5.0).data
        publish()
        self.assertIsNotNone(rejected.wait(lambda m: m.data > before, timeout), "%s not rejected" % what)

    def _restart(self, node, rejected):
        """Kill ``node``; roslaunch respawns it: its latched ``~rejected`` comes back at 0.
        Returns the wall time of the kill."""
        t_kill = time.time()
        rosnode.kill_nodes([node])
        back = rejected.wait_after(t_kill + 0.5, lambda m: m.data == 0, RESPAWN_TIMEOUT)
        self.assertIsNotNone(back, "%s did not come back after being killed" % node)
        return t_kill

    # -- reference_potential --------------------------------------------------------------------
    def test_1_reference_potential(self):
        pub = rospy.Publisher("/map", OccupancyGrid, queue_size=1, latch=True)
        potential = Latest("/reference_potential/potential", OccupancyGrid)
        rejected = Latest("/reference_potential/rejected", UInt32)
        self.assertIsNotNone(rejected.wait(timeout=30.0), "reference_potential not up")
        pub.publish(_room())
        self.assertIsNotNone(potential.wait(timeout=10.0), "no potential of a good map")
        huge = msg_from_grid(np.zeros((120, 120), np.int8), 1e4, (0.0, 0.0), "map")  # 1e4 m per cell
        self._expect_counted(rejected, lambda: pub.publish(huge), "a grid at 1e4 m/cell")
        big = msg_from_grid(np.zeros((1000, 1000), np.int8), 0.5, (0.0, 0.0), "map")  # 5000 x 5000 at 0.1 m
        self._expect_counted(rejected, lambda: pub.publish(big), "a grid over ~max_cells at 0.1 m")
        st = self._status("reference potential", lambda st: st.level == DiagnosticStatus.WARN, rospy.get_time())
        self.assertIsNotNone(st, "no WARN on /diagnostics after a refused map")
        self.assertIn("over the limit", st.message)
        self._expect_counted(rejected, lambda: pub.publish(_room(frame="odom")), "a grid in the wrong frame")
        self._expect_counted(rejected, lambda: pub.publish(_room(frame="")), "a grid without a frame")
        zero_q = _room()
        zero_q.info.origin.orientation.w = 0.0
        self._expect_counted(rejected, lambda: pub.publish(zero_q), "a grid with an all-zero quaternion")
        t_good = time.time()
        pub.publish(_room())
        self.assertIsNotNone(potential.wait_after(t_good, timeout=10.0), "no potential after the refused maps")
        self.assertIsNotNone(self._status("reference potential", lambda st: st.level == DiagnosticStatus.OK,
                                          rospy.get_time()), "no OK after a good map")
        # Killed and respawned, it takes the latched map again and publishes its potential.
        t_kill = self._restart("/reference_potential", rejected)
        again = potential.wait_after(t_kill + 0.5, timeout=RESPAWN_TIMEOUT)
        self.assertIsNotNone(again, "no potential after the respawn")
        self.assertEqual((again.info.height, again.info.width), (30, 40))

    # -- the shim -------------------------------------------------------------------------------
    def test_2_husky_shim(self):
        cmd = rospy.Publisher("/cmd_vel", Twist, queue_size=1)
        out = Latest("/husky_velocity_controller/cmd_vel", Twist)
        self.assertIsNotNone(out.wait(timeout=30.0), "husky_shim not up")

        def send(v, w, seconds):
            end = time.time() + seconds
            while time.time() < end:
                cmd.publish(_twist(v, w))
                time.sleep(0.05)

        t0 = time.time()
        send(1e300, -1e300, 2.0)  # huge: clamped to the Husky's limits
        m = out.wait_after(t0 + 1.5)
        self.assertIsNotNone(m)
        self.assertTrue(0.5 < m.linear.x <= 1.0 + 1e-9 and -2.0 - 1e-9 <= m.angular.z < -1.0, (m.linear.x, m.angular.z))
        t1 = time.time()
        send(float("inf"), 0.0, 0.5)  # non-finite: dropped, the target becomes zero
        time.sleep(1.0)
        self.assertEqual(out.wait_after(t1 + 1.2).linear.x, 0.0)
        st = self._status("velocity shim", lambda st: any(kv.key == "rejected" and int(kv.value) >= 1
                                                          for kv in st.values), rospy.get_time())
        self.assertIsNotNone(st, "the shim did not count the non-finite commands")
        # Killed while driving: it comes back idle (zero output, OK), then follows commands.
        stop = threading.Event()

        def drive():
            while not stop.is_set():
                send(0.3, 0.0, 0.1)

        threading.Thread(target=drive, daemon=True).start()
        t_kill = time.time()
        rosnode.kill_nodes(["/husky_shim"])
        back = out.wait_after(t_kill + 1.0, lambda m: abs(m.linear.x - 0.3) < 1e-6, RESPAWN_TIMEOUT)
        stop.set()
        self.assertIsNotNone(back, "the respawned shim does not follow cmd_vel")
        idle = self._status("velocity shim", lambda st: st.level == DiagnosticStatus.OK and "idle" in st.message,
                            rospy.get_time(), 5.0)
        self.assertIsNotNone(idle, "the respawned shim is not OK when idle")

    # -- the simulator, a local costmap and the tracker on it ---------------------------------------
    def test_3_simulator_costmap_tracker(self):
        sim_rej = Latest("/sim/husky_sim/rejected", UInt32)
        cm_rej = Latest("/sim/move_base/local_costmap/rejected", UInt32)
        trk_rej = Latest("/sim/obstacle_tracker/rejected", UInt32)
        scans = Latest("/sim/front/scan", LaserScan)
        costmap = Latest("/sim/move_base/local_costmap/costmap", OccupancyGrid)
        obstacles = Latest("/sim/obstacles", DynamicObstacleArray)
        for rej, what in ((sim_rej, "husky_sim"), (cm_rej, "local_costmap"), (trk_rej, "obstacle_tracker")):
            self.assertIsNotNone(rej.wait(timeout=30.0), "%s not up" % what)
        # The simulator killed: it comes back with scans stamped after the kill, and OK.
        t_kill = self._restart("/sim/husky_sim", sim_rej)
        self.assertIsNotNone(scans.wait_after(t_kill, lambda m: m.header.stamp.to_sec() > t_kill, 10.0),
                             "no scans after the simulator's respawn")
        self.assertIsNotNone(self._status("simulator", lambda st: st.level == DiagnosticStatus.OK, t_kill, 5.0),
                             "the simulator is not OK on /diagnostics after its respawn")
        cmd = rospy.Publisher("/sim/husky_velocity_controller/cmd_vel", Twist, queue_size=1)
        time.sleep(0.5)
        self._expect_counted(sim_rej, lambda: cmd.publish(_twist(float("inf"), 0.0)), "an infinite command")
        self._expect_counted(sim_rej, lambda: cmd.publish(_twist(0.0, float("nan"))), "a NaN command")
        # The costmap and the tracker killed: back, publishing, and no rejection counted while
        # they wait for their first transforms (the first scans come before them).
        t_kill = time.time()
        rosnode.kill_nodes(["/sim/move_base/local_costmap", "/sim/obstacle_tracker"])
        for rej, what in ((cm_rej, "local_costmap"), (trk_rej, "obstacle_tracker")):
            self.assertIsNotNone(rej.wait_after(t_kill + 0.5, lambda m: m.data == 0, RESPAWN_TIMEOUT),
                                 "%s did not come back" % what)
        self.assertIsNotNone(costmap.wait_after(t_kill + 0.5, timeout=10.0), "no costmap after the respawn")
        self.assertIsNotNone(obstacles.wait_after(t_kill + 0.5, timeout=10.0), "no obstacles after the respawn")
        time.sleep(2.0)
        self.assertEqual(cm_rej.wait().data, 0, "the costmap counted its first scans as malformed")
        self.assertEqual(trk_rej.wait().data, 0, "the tracker counted its first scans as malformed")
        # Bad input into the costmap: counted; old and out-of-order scans are not applied and not malformed.
        scan_pub = rospy.Publisher("/sim/front/scan", LaserScan, queue_size=5)
        map_pub = rospy.Publisher("/sim/map", OccupancyGrid, queue_size=1)
        obs_pub = rospy.Publisher("/sim/obstacles", DynamicObstacleArray, queue_size=1)
        time.sleep(1.0)
        template = scans.wait()
        for age in (5.0, 0.3):
            old = LaserScan(header=template.header, angle_min=template.angle_min, angle_max=template.angle_max,
                            angle_increment=template.angle_increment, range_min=template.range_min,
                            range_max=template.range_max, ranges=template.ranges)
            old.header.stamp = rospy.Time.now() - rospy.Duration(age)
            scan_pub.publish(old)
            time.sleep(0.2)
        self.assertEqual(cm_rej.wait().data, 0, "old scans counted as malformed by the costmap")
        short = LaserScan(header=template.header, angle_min=template.angle_min, angle_max=template.angle_max,
                          angle_increment=template.angle_increment, range_min=template.range_min,
                          range_max=template.range_max, ranges=template.ranges[:50])

        def publish_short():
            short.header.stamp = rospy.Time.now()
            scan_pub.publish(short)

        self._expect_counted(cm_rej, publish_short, "a scan with too few ranges")
        zero_q = msg_from_grid(np.zeros((40, 40), np.int8), 0.3, (0.0, 0.0), "map", rospy.Time.now())
        zero_q.info.origin.orientation.w = 0.0
        self._expect_counted(cm_rej, lambda: map_pub.publish(zero_q), "a map with an all-zero quaternion")

        def obstacles_msg(frame, length):
            arr = DynamicObstacleArray()
            arr.header.stamp, arr.header.frame_id = rospy.Time.now(), frame
            arr.obstacles = [obstacle_msg(1, 5.0, 5.0, 0.0, 0.5, 0.0, length, 0.5, arr.header)]
            return arr

        self._expect_counted(cm_rej, lambda: obs_pub.publish(obstacles_msg("map", float("nan"))),
                             "an obstacle of NaN length")
        self._expect_counted(cm_rej, lambda: obs_pub.publish(obstacles_msg("nowhere", 0.7)),
                             "obstacles in an unknown frame")
        # Still updating. A standing robot's window publishes only what changes (as costmap_2d
        # does), so the proof is the update count on /diagnostics going up.
        def updates_after(after, more_than=-1):
            st = self._status("local_costmap: costmap", lambda st: any(
                kv.key == "updates" and int(kv.value) > more_than for kv in st.values), after, 5.0)
            return None if st is None else [int(kv.value) for kv in st.values if kv.key == "updates"][0]

        t_ok = time.time()
        before = updates_after(rospy.get_time())
        self.assertIsNotNone(before, "no costmap diagnostics")
        self.assertIsNotNone(updates_after(rospy.get_time(), before), "the costmap stopped updating")
        self.assertIsNotNone(obstacles.wait_after(t_ok, lambda m: m.header.frame_id == "map"
                                                  and len(m.obstacles) > 0, timeout=5.0),
                             "the tracker stopped tracking")

    # -- the navigation node --------------------------------------------------------------------
    def test_4_navigation(self):
        rejected = Latest("/move_base/rejected", UInt32)
        self.assertIsNotNone(rejected.wait(timeout=60.0), "move_base not up")
        client = actionlib.SimpleActionClient("move_base", MoveBaseAction)
        self.assertTrue(client.wait_for_server(rospy.Duration(30.0)), "no move_base action server")

        def goal(x, y, qw=1.0, frame="map"):
            g = MoveBaseGoal()
            g.target_pose.header.frame_id, g.target_pose.header.stamp = frame, rospy.Time.now()
            g.target_pose.pose.position.x, g.target_pose.pose.position.y = x, y
            g.target_pose.pose.orientation.w = qw
            return g

        for g, what in ((goal(float("nan"), 0.0), "a NaN goal"), (goal(2.0, 0.0, qw=0.0), "an all-zero quaternion"),
                        (goal(2.0, 0.0, frame="nowhere"), "a goal in an unknown frame")):
            client.send_goal(g)
            client.wait_for_result(rospy.Duration(5.0))
            self.assertEqual(client.get_state(), GoalStatus.REJECTED, what)
        odom = rospy.Publisher("/bi/odom", Odometry, queue_size=5)
        grid = rospy.Publisher("/move_base/global_costmap/costmap", OccupancyGrid, queue_size=1)
        time.sleep(1.0)
        nan_odom = Odometry()
        nan_odom.header.stamp, nan_odom.twist.twist.linear.x = rospy.Time.now(), float("nan")
        self._expect_counted(rejected, lambda: odom.publish(nan_odom), "a NaN odometry")
        zero_q = msg_from_grid(np.zeros((40, 40), np.int8), 0.05, (0.0, 0.0), "map", rospy.Time.now())
        zero_q.info.origin.orientation.w = 0.0
        self._expect_counted(rejected, lambda: grid.publish(zero_q), "a costmap with an all-zero quaternion")
        huge = msg_from_grid(np.zeros((120, 120), np.int8), 1e4, (0.0, 0.0), "map", rospy.Time.now())
        self._expect_counted(rejected, lambda: grid.publish(huge), "a costmap at 1e4 m/cell")
        # Odometry 5 s old during a goal: the robot is held with an ERROR naming it.
        stop = threading.Event()

        def old_odometry():
            while not stop.is_set():
                m = Odometry()
                m.header.stamp = rospy.Time.now() - rospy.Duration(5.0)
                odom.publish(m)
                time.sleep(0.1)

        threading.Thread(target=old_odometry, daemon=True).start()
        t_goal = rospy.get_time()
        client.send_goal(goal(2.0, 1.0))
        st = self._status("navigation", lambda st: st.level == DiagnosticStatus.ERROR and "stale odometry" in st.message,
                          t_goal, 5.0)
        stop.set()
        client.cancel_all_goals()
        self.assertIsNotNone(st, "old odometry not reported during a goal")
        self.assertIn("/bi/odom", st.message)
        # Killed and respawned: the action server is back and the node is OK when idle.
        t_kill = self._restart("/move_base", rejected)
        client = actionlib.SimpleActionClient("move_base", MoveBaseAction)
        self.assertTrue(client.wait_for_server(rospy.Duration(30.0)), "no action server after the respawn")
        idle = self._status("navigation", lambda st: st.level == DiagnosticStatus.OK, t_kill, 10.0)
        self.assertIsNotNone(idle, "the respawned navigation node is not OK when idle")


if __name__ == "__main__":
    rostest.rosrun("npfield_ros1", "bad_input_nodes", TestBadInputNodes)
