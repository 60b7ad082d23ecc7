"""husky_shim node: ``cmd_vel`` (geometry_msgs/Twist) in, ``husky_velocity_controller/cmd_vel``
out at ``~rate``; ``e_stop`` (std_msgs/Bool) latches zero; its state on ``/diagnostics``
(diagnostic_updater, 1 Hz: OK driving or idle, ERROR with the e-stop engaged)."""

import rospy
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Twist
from std_msgs.msg import Bool

from npfield_ros1.husky import HuskyShim, HuskyShimConfig
from npfield_ros1.ros.node import diagnostics, publish, run


class HuskyShimNode:
    def __init__(self, cfg: HuskyShimConfig):
        self.shim = HuskyShim(cfg)
        self.pub = rospy.Publisher("husky_velocity_controller/cmd_vel", Twist, queue_size=1)
        self.diag, self.diag_timer = diagnostics("husky", "velocity shim", self.on_diagnostics)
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
        publish(self.pub, out)  # a topic closed by the shutdown is not an error

    def on_diagnostics(self, stat):
        st = self.shim.status()
        if st["estop"]:
            stat.summary(DiagnosticStatus.ERROR, "e-stop engaged: output held at zero")
        elif st["timed_out"]:  # no cmd_vel within the watchdog: the normal idle state
            stat.summary(DiagnosticStatus.OK, "idle (no cmd_vel within the watchdog: output zero)")
        else:
            stat.summary(DiagnosticStatus.OK, "driving")
        for k, v in st.items():
            stat.add(k, str(v))
        return stat

def main():
    return run("husky_shim", HuskyShimConfig, HuskyShimNode)
