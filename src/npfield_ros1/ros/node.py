"""What every node shares: private parameters into its config, the start-up that turns a
bad parameter into a fatal log and exit code 2, and the latched ``~rejected`` counter for
malformed input."""

import time

import diagnostic_updater
import rospy
from std_msgs.msg import UInt32

from npfield_ros1.config import from_dict


def private_config(cls):
    """The node's private parameters that ``cls`` knows into ``cls`` (validated; only nodes
    read the parameter server). Other keys under ``~`` belong to roslaunch and are skipped."""
    params = {k: v for k, v in rospy.get_param("~", {}).items() if k in cls.__dataclass_fields__}
    return from_dict(cls, params, rospy.get_name())


def run(name: str, config_cls, node_cls):
    """init_node, read the config, construct the one node object, spin."""
    rospy.init_node(name)
    try:
        node = node_cls(private_config(config_cls))
    except Exception as exc:  # a bad parameter or file: say which and exit non-zero
        rospy.logfatal("%s: %s" % (name, exc))
        raise SystemExit(2)
    rospy.spin()
    return node


def shutting_down() -> bool:
    return rospy.is_shutdown() or rospy.core.is_shutdown_requested()


def publish(pub, msg) -> None:
    """``pub.publish(msg)``; a topic closed by the node's shutdown (Ctrl-C, roslaunch or
    rostest ending) is not an error, anything else is raised."""
    try:
        pub.publish(msg)
    except (rospy.ROSException, ValueError):
        if not shutting_down():
            raise


class Rejections:
    """Counts malformed input on the latched ``~rejected`` (std_msgs/UInt32) and logs it,
    throttled, without letting it stop the node."""

    def __init__(self, node: str, period: float = 5.0):
        self.node, self.period, self.count = node, period, 0
        self.pub = rospy.Publisher("~rejected", UInt32, queue_size=1, latch=True)
        self.pub.publish(UInt32(0))

    def __call__(self, message: str) -> None:
        self.count += 1
        self.pub.publish(UInt32(self.count))
        rospy.logwarn_throttle(self.period, "%s: %s (%d so far)" % (self.node, message, self.count))


class TransformWait:
    """A node's first inputs can come before its TF listener holds their transform (the
    listener starts with the node; a scan stamped before the first transform received is
    an extrapolation into the past, which no waiting cures). For ``grace`` s after the
    first lookup, until one succeeds, a failed lookup is waited out (logged, not counted as
    malformed input); after that every failure counts."""

    def __init__(self, node: str, grace: float = 2.0):
        self.node, self.grace, self.t0, self.ready = node, grace, None, False

    def succeeded(self) -> None:
        self.ready = True

    def tolerated(self, exc) -> bool:
        """Whether the failed lookup ``exc`` falls in the start-up grace."""
        if self.ready:
            return False
        now = time.monotonic()
        if self.t0 is None:
            self.t0 = now
        if now - self.t0 > self.grace:
            return False
        rospy.loginfo_throttle(1.0, "%s: waiting for the first transform (%s)" % (self.node, exc))
        return True


def diagnostics(hardware_id: str, name: str, callback, period: float = 1.0):
    """A diagnostic_updater on ``/diagnostics`` with one task, updated every ``period`` s
    (rqt_robot_monitor's rate); returns (updater, timer): keep both referenced."""
    updater = diagnostic_updater.Updater()
    updater.setHardwareID(hardware_id)
    updater.add(name, callback)

    def update(_event):
        try:
            updater.update()
        except (rospy.ROSException, ValueError):  # the topic closed by the shutdown
            if not shutting_down():
                raise

    return updater, rospy.Timer(rospy.Duration(period), update)
