#!/usr/bin/env python3
"""rostest: the navigation node (move_base) on the simulated world, driven as a fleet tool
drives move_base: actionlib's SimpleActionClient.

``~case``: ``goal`` (a goal across a walker's track in the default scene: SUCCEEDED in time, the
ground-truth collision flag never set, cmd_vel at controller_frequency, ~stats read; then
live tuning through dynamic_reconfigure's client: a lower speed limit holds at once, a bad
set is refused) or
``plugin`` (the goal case's goal with the launch file's local planner: SUCCEEDED in time,
no ground-truth contact, a positive minimum clearance) or ``doorway`` (the stack on RTAB-Map's
interfaces, the local costmap fed by the second RTAB-Map's local grid: ``~goal`` reached
through the doorway ``~door`` within ``~time_limit`` without a contact) or
``walkers`` (``~goal`` through the crossing of all three walkers' tracks: SUCCEEDED within
``~time_limit`` without a contact, each walker having come within ``~walker_range`` of the
robot on the way) or
``interfaces`` (malformed input counted, preempt by a second goal, cancel stops the base
within 0.2 s, in-wall, off-map and unreachable goals ABORTED with a reason, make_plan,
clear_costmaps, move_base_simple/goal, /diagnostics) or ``faults`` (on the way to the goal
the tracker is killed and respawned by roslaunch, and the odometry stops for 2 s: the
robot goes on without tracked walkers, stops without odometry, /diagnostics says why each
time, and the goal still SUCCEEDED without a collision).
"""

import math
import threading
import time
import unittest
import xmlrpc.client

import actionlib
import dynamic_reconfigure.client
import numpy as np
import rosgraph
import rosnode
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Twist
from move_base_msgs.msg import MoveBaseAction
from map_msgs.msg import OccupancyGridUpdate
from nav_msgs.msg import OccupancyGrid, Odometry
from nav_msgs.srv import GetPlan
from std_msgs.msg import Bool, Float64, UInt32
from std_srvs.srv import Empty
from visualization_msgs.msg import MarkerArray

from npfield_ros1.geometry.kinematics import HUSKY_MAX_V
from npfield_ros1.msg import DynamicObstacleArray, NavigationStats
from npfield_ros1.ros.conversions import obstacle_from_msg
from ros_helpers import Latest, move_base_goal, wait_for_subscriber


class Collisions:
    """Whether the ground-truth collision flag was ever set (kept as a flag, not a list), the
    simulator's contact counter (it counts contacts at every physics step, so one shorter
    than the flag's 20 Hz still shows), the smallest clearance seen, and the pose track."""

    def __init__(self, track_limit=20000):
        self.seen = self.any = False
        self.pose = self.walkers = None  # the newest ground truth, to say where a collision was
        self.closest = {}  # walker id -> the smallest centre distance from the robot seen
        self.contacts = None  # the newest contact counter
        self.min_clearance = float("inf")
        self.track, self.track_limit = [], track_limit  # ground-truth (x, y), bounded
        self.subs = [rospy.Subscriber("/husky_sim/ground_truth/collision", Bool, self._cb, queue_size=10),
                     rospy.Subscriber("/husky_sim/ground_truth/collisions", UInt32, self._contacts, queue_size=10),
                     rospy.Subscriber("/husky_sim/ground_truth/min_clearance", Float64, self._clearance,
                                      queue_size=10),
                     rospy.Subscriber("/husky_sim/ground_truth/pose", PoseStamped, self._pose, queue_size=1),
                     rospy.Subscriber("/husky_sim/ground_truth/walkers", DynamicObstacleArray, self._walkers,
                                      queue_size=1)]

    def _contacts(self, m):
        self.contacts = m.data

    def _clearance(self, m):
        self.min_clearance = min(self.min_clearance, m.data)

    def _pose(self, m):
        self.pose = m
        if len(self.track) < self.track_limit:
            self.track.append((m.pose.position.x, m.pose.position.y))

    def _walkers(self, m):
        self.walkers = m
        if self.pose is not None:
            p = self.pose.pose.position
            for w in map(obstacle_from_msg, m.obstacles):
                d = math.hypot(w.x - p.x, w.y - p.y)
                self.closest[w.id] = min(self.closest.get(w.id, float("inf")), d)

    def _cb(self, m):
        self.seen = True
        if m.data and not self.any:
            p = self.pose.pose.position if self.pose is not None else None
            walkers = [] if self.walkers is None else [
                "(%.2f, %.2f)" % (w.x, w.y) for w in map(obstacle_from_msg, self.walkers.obstacles)]
            rospy.logwarn("navigation: collision at %.1f, robot at %s, walkers %s" % (
                time.time(), "(%.2f, %.2f)" % (p.x, p.y) if p else "?", " ".join(walkers)))
        self.any = self.any or bool(m.data)


class Stats:
    """Latencies of ~stats while CONTROLLING (bounded)."""

    def __init__(self, limit=5000):
        self.lock, self.limit, self.latency, self.missed = threading.Lock(), limit, [], 0
        self.changes, self.last = [], None  # (time, state, planner status, message) when they change
        self.sub = rospy.Subscriber("/move_base/stats", NavigationStats, self._cb, queue_size=50)

    def _cb(self, m):
        with self.lock:
            self.missed = m.missed_cycles
            if m.state == "CONTROLLING" and len(self.latency) < self.limit:
                self.latency.append(m.latency)
            key = (m.state, m.planner_status.split(":")[0])
            if key != self.last and len(self.changes) < 200:
                self.last = key
                self.changes.append("%.1f %s %s %s" % (time.time(), m.state, m.planner_status, m.message[:120]))


class TestNavigation(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_navigation")
        cls.case = rospy.get_param("~case", "goal")
        cls.rate_hz = float(rospy.get_param("~controller_frequency", 10.0))
        cls.client = actionlib.SimpleActionClient("move_base", MoveBaseAction)
        assert cls.client.wait_for_server(rospy.Duration(60.0)), "no move_base action server"
        cls.cmd = Latest("/cmd_vel", Twist)
        cls.collisions = Collisions()
        cls.stats = Stats()
        cls.diag = Latest("/diagnostics", DiagnosticArray)
        for topic in ("/move_base/global_costmap/costmap", "/move_base/local_costmap/costmap"):
            assert Latest(topic, OccupancyGrid).wait(timeout=60.0) is not None, "no %s" % topic

    def _run(self, g, timeout):
        self.client.send_goal(g)
        done = self.client.wait_for_result(rospy.Duration(timeout))
        return done, self.client.get_state(), self.client.get_goal_status_text()

    def _assert_arrived_safely(self, done, timeout, contacts_before):
        """SUCCEEDED within ``timeout``, and the simulator's ground truth: the collision flag
        never set, no contact counted since ``contacts_before``, a positive minimum clearance."""
        state, text = self.client.get_state(), self.client.get_goal_status_text()
        with self.stats.lock:
            rospy.loginfo("navigation: states\n" + "\n".join(self.stats.changes))
        self.assertTrue(done, "no result within %.0f s" % timeout)
        self.assertEqual(state, GoalStatus.SUCCEEDED, "state %d: %s" % (state, text))
        self.assertTrue(self.collisions.seen, "no ground truth")
        self.assertFalse(self.collisions.any, "the simulator reported a collision")
        time.sleep(0.2)  # a counter published after the result
        self.assertEqual(self.collisions.contacts, contacts_before, "the simulator counted contacts")
        self.assertGreater(self.collisions.min_clearance, 0.0, "minimum clearance %.3f m" %
                           self.collisions.min_clearance)
        rospy.loginfo("navigation: minimum ground-truth clearance %.3f m" % self.collisions.min_clearance)

    def _wait_plannable(self, x, y, timeout=30.0):
        """Until make_plan finds a path from the robot to (x, y): the global costmap has the map
        there (a plugin that starts fast has its action server up before the costmap has the
        static map, and a goal in unknown space is ABORTED at once)."""
        make_plan = rospy.ServiceProxy("/move_base/make_plan", GetPlan)
        make_plan.wait_for_service(timeout)
        target = PoseStamped()
        target.header.frame_id = "map"
        target.pose.position.x, target.pose.position.y, target.pose.orientation.w = x, y, 1.0
        end = time.time() + timeout
        while time.time() < end:
            if len(make_plan(PoseStamped(), target, 0.0).plan.poses) > 1:
                return
            time.sleep(0.5)
        self.fail("no plan to (%.2f, %.2f) within %.0f s" % (x, y, timeout))

    def _contacts_now(self):
        end = time.time() + 5.0
        while self.collisions.contacts is None and time.time() < end:
            time.sleep(0.05)
        self.assertIsNotNone(self.collisions.contacts, "no ground-truth contact counter")
        return self.collisions.contacts

    def test_goal_past_walker(self):
        if self.case != "goal":
            self.skipTest("case %s" % self.case)
        horizon = Latest("/move_base/horizon", MarkerArray)
        potential = Latest("/move_base/potential", OccupancyGrid)
        self._wait_plannable(7.0, 2.0)
        contacts = self._contacts_now()
        t0 = time.time()
        # South-east past the end of walker 1's track (the robot's path crosses it), a goal at least
        # 2 m from every walker's track: a robot standing at its goal cannot be walked into.
        self.client.send_goal(move_base_goal(7.0, 2.0, 0.0))
        # cmd_vel at controller_frequency while it drives (after it has started).
        moved = self.cmd.wait(lambda m: abs(m.linear.x) > 0.05, timeout=20.0)
        with self.stats.lock:
            states = "\n".join(self.stats.changes)
        self.assertIsNotNone(moved, "the robot never moved; states:\n" + states)
        rate = self.cmd.rate(5.0)
        done = self.client.wait_for_result(rospy.Duration(90.0))
        elapsed = time.time() - t0
        self._assert_arrived_safely(done, 90.0, contacts)
        self.assertLessEqual(abs(rate - self.rate_hz), 0.1 * self.rate_hz, "cmd_vel at %.2f Hz" % rate)
        with self.stats.lock:
            lat = np.array(self.stats.latency)
        self.assertGreater(len(lat), 20)
        rospy.loginfo("navigation: goal in %.1f s, cmd_vel %.2f Hz, latency median %.1f ms p95 %.1f ms (n=%d), "
                      "missed cycles %d" % (elapsed, rate, 1e3 * np.median(lat), 1e3 * np.percentile(lat, 95),
                                            len(lat), self.stats.missed))
        # RViz's views while driving: the footprints along the plan, the model's potential.
        self.assertIsNotNone(horizon.wait(lambda m: any(k.ns == "footprint" for k in m.markers), 1.0),
                             "no ~horizon footprints")
        pot = potential.wait(timeout=1.0)
        self.assertIsNotNone(pot, "no ~potential")
        self.assertEqual((pot.info.width, pot.info.height, pot.header.frame_id), (25, 25, "map"))
        self.assertTrue(0 <= min(pot.data) and max(pot.data) <= 100 and max(pot.data) > 0)
        # Goal reached and stopped: cmd_vel falls silent after a few zeros.
        last = self.cmd.wait(timeout=1.0)
        self.assertEqual((last.linear.x, last.angular.z), (0.0, 0.0))

    def test_plugin_past_walker(self):
        if self.case != "plugin":
            self.skipTest("case %s" % self.case)
        # The goal case's scene and verdict with the local planner the launch file chose.
        planner = rospy.get_param("/move_base/base_local_planner")
        self._wait_plannable(7.0, 2.0)
        contacts = self._contacts_now()
        t0 = time.time()
        done, _, _ = self._run(move_base_goal(7.0, 2.0, 0.0), 90.0)
        elapsed = time.time() - t0
        self._assert_arrived_safely(done, 90.0, contacts)
        rospy.loginfo("navigation: %s reached the goal in %.1f s, minimum clearance %.3f m" % (
            planner, elapsed, self.collisions.min_clearance))

    def test_three_walkers(self):
        if self.case != "walkers":
            self.skipTest("case %s" % self.case)
        gx, gy, gyaw = [float(v) for v in rospy.get_param("~goal")]
        limit = float(rospy.get_param("~time_limit"))
        near = float(rospy.get_param("~walker_range"))
        self._wait_plannable(gx, gy)
        contacts = self._contacts_now()
        self.collisions.closest.clear()
        t0 = time.time()
        done, _, _ = self._run(move_base_goal(gx, gy, gyaw), limit)
        elapsed = time.time() - t0
        self._assert_arrived_safely(done, limit, contacts)
        closest = dict(self.collisions.closest)
        rospy.loginfo("navigation: three walkers, goal in %.1f s, closest approach per walker %s, minimum "
                      "clearance %.3f m" % (elapsed, {k: round(v, 2) for k, v in sorted(closest.items())},
                                            self.collisions.min_clearance))
        # The walkers were met on the way, not avoided by timing: each came that close.
        self.assertEqual(len(closest), 3, "walkers seen: %s" % sorted(closest))
        far = {k: round(v, 2) for k, v in closest.items() if v > near}
        self.assertEqual(far, {}, "walkers that never came within %.1f m of the robot" % near)

    def _connected(self, node, topic):
        """Whether ``node`` has a live inbound connection on ``topic`` (its bus info)."""
        uri = rosnode.get_api_uri(rosgraph.Master("/test_navigation"), node, skip_cache=True)
        if not uri:
            return False
        code, _, info = xmlrpc.client.ServerProxy(uri).getBusInfo("/test_navigation")
        return code == 1 and any(c[4] == topic and c[2] == "i" and c[5] for c in info)

    def test_doorway(self):
        if self.case != "doorway":
            self.skipTest("case %s" % self.case)
        # The stack on RTAB-Map's interfaces alone: no Cartographer map; the global costmap and
        # the tracker connected to RTAB-Map's grid map, the local costmap to the second
        # RTAB-Map's local grid (its obstacle layer's second source).
        pubs = dict(rosgraph.Master("/test_navigation").getSystemState()[0])
        self.assertNotIn("/map", pubs, "a Cartographer map is published")
        self.assertIn("/husky_sim", pubs.get("/rtabmap_local/grid_map", []))
        end = time.time() + 20.0
        wanted = [("/move_base/global_costmap", "/rtabmap/grid_map"), ("/obstacle_tracker", "/rtabmap/grid_map"),
                  ("/move_base/local_costmap", "/rtabmap/grid_map"),
                  ("/move_base/local_costmap", "/rtabmap_local/grid_map")]
        while wanted and time.time() < end:
            wanted = [w for w in wanted if not self._connected(*w)]
            time.sleep(0.5)
        self.assertEqual(wanted, [], "not connected (node, topic)")
        gx, gy, gyaw = [float(v) for v in rospy.get_param("~goal")]
        x_min, x_max, wall_y = [float(v) for v in rospy.get_param("~door")]  # the doorway in a wall along x
        limit = float(rospy.get_param("~time_limit"))
        self._wait_plannable(gx, gy)
        contacts = self._contacts_now()
        start = self.collisions.pose.pose.position
        t0 = time.time()
        done, _, _ = self._run(move_base_goal(gx, gy, gyaw), limit)
        elapsed = time.time() - t0
        self._assert_arrived_safely(done, limit, contacts)
        # Through the doorway: the ground-truth track crosses the wall's line inside it.
        track = np.array(self.collisions.track)
        side = np.sign(track[:, 1] - wall_y)
        k = np.nonzero(side[:-1] != side[1:])[0]
        self.assertGreater(len(k), 0, "the robot never crossed y = %.2f (from %.2f)" % (wall_y, start.y))
        xs = track[k, 0]
        self.assertTrue(np.all((xs > x_min) & (xs < x_max)), "crossed y = %.2f at x %s, the doorway is %.2f-%.2f" % (
            wall_y, np.round(xs, 2).tolist(), x_min, x_max))
        rospy.loginfo("navigation: through the doorway at x %s in %.1f s, minimum clearance %.3f m" % (
            np.round(xs, 2).tolist(), elapsed, self.collisions.min_clearance))

    def test_live_tuning(self):
        if self.case != "goal":
            self.skipTest("case %s" % self.case)
        client = dynamic_reconfigure.client.Client("/move_base/NPFieldDynamicMLP", timeout=10.0)
        running = client.get_configuration(timeout=5.0)
        # The server reports what planners.yaml set, not the .cfg's defaults.
        self.assertAlmostEqual(running["speed"], 0.4)
        self.assertAlmostEqual(running["limits_v_max"], 0.5)
        got = client.update_configuration({"limits_v_max": 0.25, "speed": 0.2, "people_speed": 0.1})
        self.assertAlmostEqual(got["limits_v_max"], 0.25)
        # A goal back towards the start: the new limit holds from the first command on, up
        # to an escape (a walker predicted to reach the robot, or a lost one that may), which
        # runs within the base's limits by design.
        sent, escaped = [], []  # (receive time, linear.x); receive times of cycles that chose an escape
        sub = rospy.Subscriber("/cmd_vel", Twist, lambda m: sent.append((time.time(), m.linear.x)))
        esc = rospy.Subscriber("/move_base/stats", NavigationStats,
                               lambda m: escaped.append(time.time()) if ":evade_" in m.planner_status else None)
        self.client.send_goal(move_base_goal(3.0, 6.0, math.pi))
        self.assertIsNotNone(self.cmd.wait(lambda m: m.linear.x > 0.05, timeout=20.0), "the robot never moved")
        time.sleep(6.0)
        self.client.cancel_goal()
        sub.unregister()
        esc.unregister()
        # A cycle publishes cmd_vel, then its stats: the escape's own command comes just
        # before the stats that name it, the previous cycle's a control period (0.1 s) earlier.
        first_escape = min(escaped, default=math.inf) - 0.05
        planned = [v for t, v in sent if t < first_escape]
        self.assertTrue(any(v > 0.05 for v in planned), "no plan drove before the first escape")
        self.assertLessEqual(max(planned), 0.25 + 1e-6, "cmd_vel %.3f m/s above the tuned limit" % max(planned))
        fastest = max(v for _, v in sent)
        self.assertLessEqual(fastest, HUSKY_MAX_V + 1e-6, "cmd_vel %.3f m/s above the base's limit" % fastest)
        # people_speed above speed is refused: the answer carries the running values.
        got = client.update_configuration({"people_speed": 0.35})
        self.assertAlmostEqual(got["people_speed"], 0.1)
        self.assertAlmostEqual(client.get_configuration(timeout=5.0)["people_speed"], 0.1)
        client.update_configuration({"limits_v_max": 0.5, "speed": 0.4, "people_speed": 0.2})

    def test_interfaces(self):
        if self.case != "interfaces":
            self.skipTest("case %s" % self.case)
        # Malformed input is counted on ~rejected and the node stays up: NaN odometry and a
        # costmap update outside the costmap (publishers held, a publish before the
        # connection is up is lost).
        rejected = Latest("/move_base/rejected", UInt32)
        odom_pub = rospy.Publisher("/odometry/filtered", Odometry, queue_size=5)
        upd_pub = rospy.Publisher("/move_base/local_costmap/costmap_updates", OccupancyGridUpdate, queue_size=5)
        bad_odom = Odometry()
        bad_odom.header.stamp = rospy.Time.now()
        bad_odom.twist.twist.linear.x = float("nan")
        bad_upd = OccupancyGridUpdate()
        bad_upd.x, bad_upd.y, bad_upd.width, bad_upd.height, bad_upd.data = 10000, 0, 1, 1, [0]
        end = time.time() + 10.0
        while time.time() < end and rejected.wait(lambda m: m.data >= 2, timeout=0.2) is None:
            odom_pub.publish(bad_odom)
            upd_pub.publish(bad_upd)
        self.assertIsNotNone(rejected.wait(lambda m: m.data >= 2, timeout=1.0), "malformed input not counted")

        # make_plan: a plan to a free cell, none into a wall. The cell is 2 m off every
        # walker's track: a walker the global costmap marks there puts the goal in an obstacle.
        make_plan = rospy.ServiceProxy("/move_base/make_plan", GetPlan)
        start, far = PoseStamped(), PoseStamped()
        far.header.frame_id = "map"
        far.pose.position.x, far.pose.position.y, far.pose.orientation.w = 3.0, 2.0, 1.0
        # The Cartographer interface's map grows as the robot's laser sweeps the hall: just
        # after start-up the cell can still be unknown, which the planner rightly treats as
        # an obstacle. Ask again until the map has it (the malformed input above can take
        # well under a second).
        deadline = time.time() + 15.0
        plan = make_plan(start, far, 0.0).plan
        while len(plan.poses) <= 1 and time.time() < deadline:
            time.sleep(0.5)
            plan = make_plan(start, far, 0.0).plan
        self.assertGreater(len(plan.poses), 1)
        self.assertAlmostEqual(plan.poses[-1].pose.position.x, 3.0, places=3)
        rospy.ServiceProxy("/move_base/clear_costmaps", Empty)()

        # An in-wall goal (the hall's south wall, y 0.2-0.5 m), one outside the map, and one
        # Theta* cannot reach (closer to the wall than half the robot's width: no plan within
        # planner_patience, after the recovery behaviours): ABORTED with the reason.
        done, state, text = self._run(move_base_goal(6.0, 0.35, 0.0), 10.0)
        self.assertTrue(done)
        self.assertEqual(state, GoalStatus.ABORTED, text)
        self.assertIn("occupied", text)
        done, state, text = self._run(move_base_goal(40.0, 6.0, 0.0), 10.0)
        self.assertEqual(state, GoalStatus.ABORTED, text)
        self.assertIn("outside", text)
        done, state, text = self._run(move_base_goal(6.0, 0.62, 0.0), 20.0)
        self.assertEqual(state, GoalStatus.ABORTED, text)
        self.assertIn("no plan within planner_patience", text)
        rospy.loginfo("navigation: unreachable goal aborted: %s" % text)

        # Preempt: a second goal replaces the first, which ends PREEMPTED (both goals off
        # the walkers' tracks, as above).
        first = actionlib.SimpleActionClient("move_base", MoveBaseAction)
        first.wait_for_server(rospy.Duration(5.0))
        first.send_goal(move_base_goal(3.0, 10.0, 0.0))
        self.assertIsNotNone(self.cmd.wait(lambda m: abs(m.linear.x) > 0.05 or abs(m.angular.z) > 0.05,
                                           timeout=20.0), "the robot never moved for the first goal")
        self.client.send_goal(move_base_goal(3.0, 2.0, 0.0))
        self.assertTrue(first.wait_for_result(rospy.Duration(5.0)))
        self.assertEqual(first.get_state(), GoalStatus.PREEMPTED)
        self.assertIsNotNone(self.cmd.wait(lambda m: abs(m.linear.x) > 0.05, timeout=20.0))
        # Cancel: cmd_vel zero within 0.2 s.
        time.sleep(1.0)
        t_cancel = time.time()
        self.client.cancel_goal()
        zero = None
        end = time.time() + 2.0
        while time.time() < end and zero is None:
            with self.cmd.cond:
                for m, t in zip(self.cmd.msgs, self.cmd.times):
                    if t >= t_cancel and m.linear.x == 0.0 and m.angular.z == 0.0:
                        zero = t
                        break
            time.sleep(0.01)
        self.assertIsNotNone(zero, "no zero cmd_vel after the cancel")
        rospy.loginfo("navigation: cmd_vel zero %.3f s after the cancel" % (zero - t_cancel))
        self.assertLessEqual(zero - t_cancel, 0.2)
        self.assertTrue(self.client.wait_for_result(rospy.Duration(5.0)))
        self.assertEqual(self.client.get_state(), GoalStatus.PREEMPTED)

        # move_base_simple/goal becomes an action goal (RViz's 2D Nav Goal): ~current_goal shows it.
        current = Latest("/move_base/current_goal", PoseStamped)
        simple = rospy.Publisher("/move_base_simple/goal", PoseStamped, queue_size=1)
        target = PoseStamped()
        target.header.frame_id = "map"
        target.pose.position.x, target.pose.position.y, target.pose.orientation.w = 5.0, 6.0, 1.0
        end = time.time() + 10.0
        while time.time() < end and current.wait(lambda m: abs(m.pose.position.x - 5.0) < 1e-6, timeout=0.3) is None:
            simple.publish(target)
        self.assertIsNotNone(current.wait(lambda m: abs(m.pose.position.x - 5.0) < 1e-6, timeout=0.5))
        self.client.cancel_all_goals()

        # The node reports on /diagnostics.
        self.assertIsNotNone(self.diag.wait(lambda a: any(st.name.endswith("navigation") for st in a.status),
                                            timeout=5.0))

    def test_faults(self):
        if self.case != "faults":
            self.skipTest("case %s" % self.case)
        # The node reads odometry through this relay (its ~odom_topic), which can pause.
        # Only the newest message, without Nagle's delay: a relay that queued would age the
        # odometry past the node's transform_tolerance on a loaded machine.
        relay = rospy.Publisher("/test_navigation/odometry", Odometry, queue_size=1, tcp_nodelay=True)
        paused = threading.Event()
        sub = rospy.Subscriber("/odometry/filtered", Odometry, lambda m: None if paused.is_set() else relay.publish(m),
                               queue_size=1, tcp_nodelay=True)
        self.assertTrue(wait_for_subscriber(relay), "move_base never subscribed to the odometry relay")

        def nav_status(pred, after):
            def ok(a):
                return a.header.stamp.to_sec() > after and any(
                    st.name.endswith("navigation") and pred(st) for st in a.status)
            return ok

        # The simulated SLAM map grows as the laser sees past the walkers: a goal sent before
        # it has seen (7, 2) is ABORTED as lying in unknown space, so it is sent again then.
        goal, end = move_base_goal(7.0, 2.0, 0.0), time.time() + 30.0
        self.client.send_goal(goal)
        while (time.time() < end and self.client.wait_for_result(rospy.Duration(1.0))
               and "unknown space" in self.client.get_goal_status_text()):
            time.sleep(1.0)
            self.client.send_goal(goal)
        moved = self.cmd.wait(lambda m: abs(m.linear.x) > 0.05, timeout=30.0)
        with self.stats.lock:
            self.assertIsNotNone(moved, "the robot never moved (goal state %d: %s); states:\n%s" % (
                self.client.get_state(), self.client.get_goal_status_text(), "\n".join(self.stats.changes)))
        # The tracker dies: the robot goes on (walkers stay costmap cells) with a WARN.
        t_kill = rospy.get_time()
        rosnode.kill_nodes(["/obstacle_tracker"])
        warn = self.diag.wait(nav_status(lambda st: st.level == 1 and "obstacles" in st.message, t_kill), 6.0)
        self.assertIsNotNone(warn, "no WARN for the missing tracked obstacles")
        rospy.loginfo("navigation: tracker killed: %s" % [st.message for st in warn.status
                                                          if st.name.endswith("navigation")])
        # roslaunch respawns it; the warning clears once obstacles arrive again.
        back = self.diag.wait(nav_status(lambda st: st.level == 0, warn.header.stamp.to_sec()), 20.0)
        self.assertIsNotNone(back, "the navigation did not return to OK after the tracker's respawn")
        # The odometry stops for 2 s: zero cmd_vel and an ERROR naming it, then resumption.
        if self.client.get_state() in (GoalStatus.PENDING, GoalStatus.ACTIVE):
            t_pause = rospy.get_time()
            paused.set()
            err = self.diag.wait(nav_status(lambda st: st.level == 2 and "odom" in st.message, t_pause), 4.0)
            self.assertIsNotNone(err, "no ERROR for the stopped odometry")
            zero = self.cmd.wait(lambda m: m.linear.x == 0.0 and m.angular.z == 0.0, timeout=1.0)
            self.assertIsNotNone(zero, "cmd_vel not zero without odometry")
            time.sleep(max(0.0, 2.0 - (rospy.get_time() - t_pause)))
            paused.clear()
        done = self.client.wait_for_result(rospy.Duration(90.0))
        sub.unregister()
        state, text = self.client.get_state(), self.client.get_goal_status_text()
        with self.stats.lock:
            rospy.loginfo("navigation: states\n" + "\n".join(self.stats.changes))
        self.assertTrue(done, "no result within 90 s")
        self.assertEqual(state, GoalStatus.SUCCEEDED, "state %d: %s" % (state, text))
        self.assertTrue(self.collisions.seen, "no ground truth")
        self.assertFalse(self.collisions.any, "the simulator reported a collision")
        alive = rosnode.get_node_names()
        self.assertIn("/move_base", alive)
        self.assertIn("/obstacle_tracker", alive)


if __name__ == "__main__":
    rostest.rosrun("npfield_ros1", "test_navigation", TestNavigation)
