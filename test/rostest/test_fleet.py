#!/usr/bin/env python3
"""rostest: two simulated Huskies under one master (namespaces husky1 and husky2, frames
prefixed husky1/ and husky2/). Each move_base gets its own goal through its own
SimpleActionClient; both SUCCEEDED without a ground-truth collision, and each robot's
frames hang under the shared map frame without crossing over."""

import time
import unittest

import actionlib
import rospy
import rostest
import tf2_ros
import yaml
from actionlib_msgs.msg import GoalStatus
from move_base_msgs.msg import MoveBaseAction
from std_msgs.msg import Bool

from ros_helpers import move_base_goal

ROBOTS = ("husky1", "husky2")


class TestFleet(unittest.TestCase):
    def test_two_robots_navigate_independently(self):
        rospy.init_node("test_fleet")
        buffer = tf2_ros.Buffer()
        tf2_ros.TransformListener(buffer)
        collided = {r: [False, False] for r in ROBOTS}  # seen, any
        for r in ROBOTS:
            rospy.Subscriber("/%s/husky_sim/ground_truth/collision" % r, Bool,
                             lambda m, r=r: collided[r].__setitem__(slice(0, 2), [True, collided[r][1] or m.data]))
        clients = {r: actionlib.SimpleActionClient("/%s/move_base" % r, MoveBaseAction) for r in ROBOTS}
        for r, c in clients.items():
            self.assertTrue(c.wait_for_server(rospy.Duration(90.0)), "no /%s/move_base" % r)
        for r in ROBOTS:
            self.assertTrue(buffer.can_transform("map", "%s/base_link" % r, rospy.Time(0), rospy.Duration(20.0)),
                            "no map -> %s/base_link" % r)
        frames = set(yaml.safe_load(buffer.all_frames_as_yaml()) or {})
        self.assertFalse(frames & {"base_link", "odom", "front_laser"}, "unprefixed frames: %s" % sorted(frames))
        time.sleep(3.0)
        # Different goals (the default scene's start is (2, 6)): one south-east past the walkers' tracks, one east.
        clients["husky1"].send_goal(move_base_goal(7.0, 2.0, 0.0))
        clients["husky2"].send_goal(move_base_goal(4.0, 6.0, 0.0))
        for r, c in clients.items():
            self.assertTrue(c.wait_for_result(rospy.Duration(120.0)), "%s: no result" % r)
            self.assertEqual(c.get_state(), GoalStatus.SUCCEEDED, "%s: %s" % (r, c.get_goal_status_text()))
        for r in ROBOTS:
            self.assertTrue(collided[r][0], "%s: no ground truth" % r)
            self.assertFalse(collided[r][1], "%s: the simulator reported a collision" % r)
        p1 = buffer.lookup_transform("map", "husky1/base_link", rospy.Time(0)).transform.translation
        p2 = buffer.lookup_transform("map", "husky2/base_link", rospy.Time(0)).transform.translation
        self.assertAlmostEqual(p1.x, 7.0, delta=0.3)
        self.assertAlmostEqual(p2.x, 4.0, delta=0.3)


if __name__ == "__main__":
    rostest.rosrun("npfield_ros1", "test_fleet", TestFleet)
