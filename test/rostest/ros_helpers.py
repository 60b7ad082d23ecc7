"""Shared pieces of the rostest scripts: a subscriber that keeps every message with its
arrival time and waits for a predicate, a wait for a publisher's first subscriber, and a
move_base goal."""

import math
import threading
import time

import rospy
from move_base_msgs.msg import MoveBaseGoal


def move_base_goal(x, y, yaw, frame="map"):
    """A MoveBaseGoal at (x, y) with heading ``yaw`` in ``frame``, stamped now."""
    g = MoveBaseGoal()
    g.target_pose.header.frame_id, g.target_pose.header.stamp = frame, rospy.Time.now()
    g.target_pose.pose.position.x, g.target_pose.pose.position.y = x, y
    g.target_pose.pose.orientation.z, g.target_pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return g


def wait_for_subscriber(pub, timeout=10.0) -> bool:
    """Whether ``pub`` has a subscriber within ``timeout`` s (a message published before the
    connection is made is lost)."""
    end = time.time() + timeout
    while time.time() < end and pub.get_num_connections() == 0:
        time.sleep(0.05)
    return pub.get_num_connections() > 0


class Latest:
    def __init__(self, topic, typ):
        self.cond = threading.Condition()
        self.msgs = []  # messages in arrival order
        self.times = []  # wall arrival times [s]
        self.sub = rospy.Subscriber(topic, typ, self._cb, queue_size=50)

    def _cb(self, m):
        with self.cond:
            self.msgs.append(m)
            self.times.append(time.time())
            self.cond.notify_all()

    def wait(self, pred=lambda m: True, timeout=10.0):
        """The newest message satisfying ``pred``, waiting up to ``timeout`` s (None if none)."""
        return self.wait_after(-math.inf, pred, timeout)

    def wait_after(self, t, pred=lambda m: True, timeout=10.0):
        """The newest message that arrived after wall time ``t`` and satisfies ``pred``."""
        end = time.time() + timeout
        with self.cond:
            while not rospy.is_shutdown():
                for m, tm in zip(reversed(self.msgs), reversed(self.times)):
                    if tm < t:
                        break
                    if pred(m):
                        return m
                left = end - time.time()
                if left <= 0:
                    return None
                self.cond.wait(min(left, 0.2))

    def rate(self, seconds):
        """Messages per second over the last ``seconds`` (after waiting that long)."""
        t0 = time.time()
        time.sleep(seconds)
        with self.cond:
            return sum(1 for t in self.times if t >= t0) / seconds
