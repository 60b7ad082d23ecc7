"""husky_shim node: ``cmd_vel`` (geometry_msgs/Twist) in, ``husky_velocity_controller/cmd_vel``
out at ``~rate``; ``e_stop`` (std_msgs/Bool) latches zero; ``~status``
(diagnostic_msgs/DiagnosticStatus) once per output."""

import rospy
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist
from std_msgs.msg import Bool

from npfield_ros1.husky import HuskyShim, HuskyShimConfig
from npfield_ros1.ros.node import run


class HuskyShimNode:
    def __init__(self, cfg: HuskyShimConfig):
        self.shim = HuskyShim(cfg)
        self.pub = rospy.Publisher("husky_velocity_controller/cmd_vel", Twist, queue_size=1)
        self.pub_status = rospy.Publisher("~status", DiagnosticStatus, queue_size=1)
        rospy.Subscriber("cmd_vel", Twist, self.on_cmd, queue_size=1)
        rospy.Subscriber("e_stop", Bool, self.on_estop, queue_size=1)
        self.timer = rospy.Timer(rospy.Duration(1.0 / cfg.rate), self.on_timer)

    def on_cmd(self, msg: Twist):
        if not self.shim.on_command(msg.linear.x, msg.angular.z, rospy.get_time()):
            rospy.logwarn_throttle(2.0, "husky_shim: dropped a non-finite cmd_vel (%d so far)" % self.shim.rejected)

    def on_estop(self, msg: Bool):
        if msg.data != self.shim.estop:
            rospy.logwarn("husky_shim: e-stop %s" % ("ENGAGED" if msg.data else "released"))
        self.shim.on_estop(msg.data)

    def on_timer(self, _event):
        v, w = self.shim.update(rospy.get_time())
        out = Twist()
        out.linear.x, out.angular.z = v, w
        self.pub.publish(out)
        st = self.shim.status()
        level = DiagnosticStatus.ERROR if st["estop"] else (DiagnosticStatus.WARN if st["timed_out"] else DiagnosticStatus.OK)
        msg = "e-stop" if st["estop"] else ("no cmd_vel (watchdog)" if st["timed_out"] else "ok")
        self.pub_status.publish(DiagnosticStatus(level=level, name="husky_shim", message=msg, hardware_id="husky",
                                                 values=[KeyValue(k, str(v)) for k, v in st.items()]))


def main():
    return run("husky_shim", HuskyShimConfig, HuskyShimNode)
