"""npfield_navigation node, launched as ``move_base``: move_base's interfaces around
:class:`npfield_ros1.navigation.Navigator`.

Action ``move_base`` (move_base_msgs/MoveBaseAction); ``move_base_simple/goal``
(geometry_msgs/PoseStamped) in; ``cmd_vel`` (geometry_msgs/Twist), ``~current_goal``
(PoseStamped), ``~<LocalPlanner>/global_plan`` and ``~<LocalPlanner>/local_plan``
(nav_msgs/Path), ``~stats`` (npfield_ros1/NavigationStats), ``/diagnostics`` and
``~rejected`` out; services ``~make_plan`` (nav_msgs/GetPlan) and ``~clear_costmaps``
(std_srvs/Empty). Inputs: see :mod:`npfield_ros1.ros.navigation_inputs`.

The control loop runs on its own thread at ``controller_frequency`` with the newest data;
a missing, stale or malformed input stops the robot (zero cmd_vel) with the reason on
``/diagnostics`` and in the action's feedback status, and navigation resumes when good
data returns (the patience timers do not run while it waits).
"""

import threading
import time
from concurrent.futures import ThreadPoolExecutor

import actionlib
import rospy
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped, Twist
from move_base_msgs.msg import MoveBaseAction, MoveBaseActionGoal, MoveBaseFeedback, MoveBaseResult
from nav_msgs.msg import OccupancyGrid, Path
from visualization_msgs.msg import MarkerArray
from nav_msgs.srv import GetPlan, GetPlanResponse
from std_srvs.srv import Empty, EmptyResponse

from npfield_ros1.msg import NavigationStats
from npfield_ros1.navigation import ABORTED, SUCCEEDED, NavigationError, Navigator, create_planners
from npfield_ros1.navigation.control_clock import ControlClock
from npfield_ros1.navigation.recovery import STOP
from npfield_ros1.planners import plan_dt
from npfield_ros1.resources import config_file
from npfield_ros1.ros.navigation_config import NavigationNodeConfig, read_config
from npfield_ros1.ros.navigation_inputs import INPUT_ERRORS, NavigationInputs
from npfield_ros1.ros.navigation_io import GoalReader, path_msg
from npfield_ros1.ros.navigation_reconfigure import LiveTuning
from npfield_ros1.ros.navigation_viz import horizon_markers, potential_msg
from npfield_ros1.ros.node import Rejections, diagnostics, publish, shutting_down


class NavigationNode:
    def __init__(self, cfg: NavigationNodeConfig, nav_cfg):
        self.cfg, self.name = cfg, rospy.get_name()
        path = cfg.planners_config or str(config_file("planners.yaml"))
        global_planner, local_planner = create_planners(cfg.base_global_planner, cfg.base_local_planner, path,
                                                        nav_cfg.xy_goal_tolerance, nav_cfg.yaw_goal_tolerance,
                                                        nav_cfg.footprint)
        # Global plans on their own thread, as move_base's planner thread: the control loop
        # keeps its rate (publishing zero) while a footprint-aware plan is made.
        self.planner_pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="global_planner")
        self.navigator = Navigator(nav_cfg, global_planner, local_planner, clear_costmaps=self.clear_costmaps,
                                   planner_pool=self.planner_pool)
        self.rejections = Rejections(self.name.split("/")[-1])
        self.clock = ControlClock(nav_cfg.controller_frequency, cfg.odometry_sync_window, rospy.get_time())
        self.inputs = NavigationInputs(cfg, self.rejections, self.clock)
        self.goals = GoalReader(self.inputs.buffer, cfg.global_frame)
        short = cfg.base_local_planner.split("/")[-1]
        self.pub_cmd = rospy.Publisher("cmd_vel", Twist, queue_size=1)
        self.pub_goal = rospy.Publisher("~current_goal", PoseStamped, queue_size=1, latch=True)
        self.pub_global_plan = rospy.Publisher("~%s/global_plan" % short, Path, queue_size=1, latch=True)
        self.pub_local_plan = rospy.Publisher("~%s/local_plan" % short, Path, queue_size=1)
        self.pub_stats = rospy.Publisher("~stats", NavigationStats, queue_size=10)
        self.pub_action_goal = rospy.Publisher("~goal", MoveBaseActionGoal, queue_size=1)
        self.pub_horizon = rospy.Publisher("~horizon", MarkerArray, queue_size=1)
        self.pub_potential = rospy.Publisher("~potential", OccupancyGrid, queue_size=1, latch=True)
        self.local_planner = local_planner
        self.plan_dt = plan_dt(local_planner)
        # Live tuning where the plugin offers it (the NPField plugins), as ~<LocalPlanner>.
        self.tuning = LiveTuning(local_planner, "~" + short) if hasattr(local_planner, "reconfigure") else None
        self.server = actionlib.ActionServer(self.name, MoveBaseAction, self.on_goal, self.on_cancel, auto_start=False)
        # Goals and cancels are booked under actionlib's lock (its callbacks hold it already) and
        # reach the navigator between cycles, so a cancel never waits for a cycle in progress;
        # the navigator itself is stepped by one thread at a time (the cycle or make_plan).
        self.lock = self.server.lock
        self.step_lock = threading.Lock()
        self.handle = None  # the goal being pursued
        self.pending = []  # navigator calls booked by goals and cancels, applied at the next cycle
        self.generation = 0  # bumped by each goal and cancel: a cycle begun before one sends nothing
        self.stop_cycles = 0  # zero commands still to send after a goal ended
        self.last_plan = None
        self.status = ("idle", DiagnosticStatus.OK, "IDLE")
        self.sub_simple = rospy.Subscriber("move_base_simple/goal", PoseStamped, self.on_simple_goal, queue_size=1)
        self.srv_plan = rospy.Service("~make_plan", GetPlan, self.on_make_plan)
        self.srv_clear = rospy.Service("~clear_costmaps", Empty, self.on_clear)
        self.diag, self.diag_timer = diagnostics(self.name, "navigation", self.on_diagnostics)
        if cfg.potential_rate > 0 and hasattr(local_planner, "potential_view"):
            self.potential_timer = rospy.Timer(rospy.Duration(1.0 / cfg.potential_rate), self.on_potential)
        self.server.start()
        # actionlib's status timer is stopped before the shutdown closes its topic (it would
        # print "publish() to a closed topic" when the node is killed or Ctrl-C'd).
        rospy.on_shutdown(self.server.status_timer.shutdown)
        self.thread = threading.Thread(target=self.loop, name="control", daemon=True)
        self.thread.start()

    # -- goals ------------------------------------------------------------------------------
    def on_simple_goal(self, msg):
        """move_base_simple/goal becomes an action goal, as move_base forwards it."""
        goal = MoveBaseActionGoal()
        goal.header.stamp = rospy.Time.now()
        goal.goal_id.stamp = goal.header.stamp
        goal.goal.target_pose = msg
        self.pub_action_goal.publish(goal)

    def on_goal(self, handle):
        try:
            g = self.goals.read(handle.get_goal().target_pose)
        except (NavigationError,) + INPUT_ERRORS as exc:
            handle.set_rejected(MoveBaseResult(), "invalid goal: %s" % exc)
            return
        if self.handle is not None:
            self.handle.set_canceled(MoveBaseResult(), "preempted by a newer goal")
        handle.set_accepted("accepted")
        self.handle = handle
        self.pending.append(("set_goal", g, rospy.get_time()))
        self.generation += 1
        self.pub_goal.publish(self.goals.pose_msg(g))

    def on_cancel(self, handle):
        if self.handle is None or handle.get_goal_id().id != self.handle.get_goal_id().id:
            return
        self.pending.append(("cancel", "cancelled"))
        self.generation += 1
        handle.set_canceled(MoveBaseResult(), "cancelled")
        self.handle = None
        self._send(STOP)  # stop now, not at the next cycle
        self.stop_cycles = self.cfg.stop_cycles

    # -- services ---------------------------------------------------------------------------
    def on_make_plan(self, req):
        snap = self.inputs.snapshot()
        resp = GetPlanResponse()
        try:
            goal = self.goals.read(req.goal)
            start = self.goals.read(req.start) if req.start.header.frame_id else snap.pose
            if snap.global_grid is None or start is None:
                raise NavigationError("no global costmap or robot pose yet")
            with self.step_lock:
                res = self.navigator.make_plan(snap.global_grid, start, goal)
        except (NavigationError,) + INPUT_ERRORS as exc:
            rospy.logwarn("%s: make_plan: %s" % (self.name, exc))
            return resp
        if res.success:
            resp.plan = path_msg(res.path, self.cfg.global_frame, rospy.Time.now(), goal[2])
        else:
            rospy.logwarn("%s: make_plan: %s" % (self.name, res.message))
        return resp

    def clear_costmaps(self):
        """Forward to the costmap nodes' ``clear_costmap`` services."""
        for which in ("global_costmap", "local_costmap"):
            name = rospy.resolve_name("~%s/clear_costmap" % which)
            rospy.wait_for_service(name, timeout=self.cfg.service_timeout)
            rospy.ServiceProxy(name, Empty)()

    def on_clear(self, _req):
        try:
            self.clear_costmaps()
        except (rospy.ROSException, rospy.ServiceException) as exc:
            rospy.logwarn("%s: clear_costmaps: %s" % (self.name, exc))
        return EmptyResponse()

    # -- the control loop -------------------------------------------------------------------
    def loop(self):
        clock = self.clock
        while not rospy.is_shutdown():
            self.inputs.wait_for_odometry()
            try:
                self.cycle()
            except Exception as exc:  # the node never dies on bad input: stop and say why
                if shutting_down():  # topics closed under a cycle (Ctrl-C, roslaunch ending): not a failure
                    break
                rospy.logerr_throttle(2.0, "%s: control cycle failed: %s" % (self.name, exc))
                self._send(STOP)
                self.status = ("control cycle failed: %s" % exc, DiagnosticStatus.ERROR, "STOPPED")
            try:
                rospy.sleep(clock.finished(rospy.get_time()))
            except rospy.ROSTimeMovedBackwardsException:
                continue  # a rosbag loop under /use_sim_time: the schedule starts over from now
            except rospy.ROSInterruptException:
                break

    def cycle(self):
        t0 = time.perf_counter()
        snap = self.inputs.snapshot()
        now = rospy.get_time()
        nav = self.navigator
        with self.step_lock:
            with self.lock:
                if self.tuning is not None:
                    self.tuning.apply()  # between cycles: never half a set
                for call in self.pending:
                    getattr(nav, call[0])(*call[1:])
                del self.pending[:]
                generation = self.generation
                if not nav.active:
                    if self.stop_cycles > 0:
                        self.stop_cycles -= 1
                        self._send(STOP)
                    self.status = (nav.message or "idle", DiagnosticStatus.OK, nav.state)
                    return
            # The step runs outside actionlib's lock: goals and cancels are booked meanwhile.
            if snap.problems:
                nav.hold(now)
                cmd, st, state = STOP, None, "STOPPED"
                message = "stopped: " + "; ".join(snap.problems)
            else:
                cmd, st = nav.step(now, snap.pose, snap.velocity, snap.global_grid, snap.local_grid, snap.obstacles,
                                   snap.local_pose)
                state, message = st.state, st.message
            with self.lock:
                if self.generation != generation:
                    return  # a goal or cancel came during the step: this command is for the old one
                self._send(cmd)
                t_pub = rospy.get_time()
                level = DiagnosticStatus.ERROR if snap.problems or state == ABORTED else (
                    DiagnosticStatus.WARN if snap.warnings else DiagnosticStatus.OK)
                self.status = ("; ".join([message] + snap.warnings), level, state)
                self._report(st, snap, message)
        if st is not None:
            self._publish_plans(st)
            if self.pub_horizon.get_num_connections() > 0:
                self.pub_horizon.publish(horizon_markers(st.local_plan, nav.cfg.footprint, snap.obstacles,
                                                         self.plan_dt, self.cfg.global_frame, rospy.Time.now()))
        self._publish_stats(st, state, message, snap, t_pub, time.perf_counter() - t0)

    def on_potential(self, _event):
        """~potential at its own rate while someone watches: evaluated outside the control
        lock, on the last cycle's encoding (each cycle makes a new one)."""
        if self.pub_potential.get_num_connections() == 0:
            return
        try:
            view = self.local_planner.potential_view(self.cfg.potential_step)
        except Exception as exc:  # a viewer must never stop the robot
            rospy.logwarn_throttle(10.0, "%s: ~potential failed: %s" % (self.name, exc))
            return
        if view is not None:
            values, origin, res = view
            publish(self.pub_potential, potential_msg(values, res, origin, self.cfg.global_frame, rospy.Time.now()))

    def _send(self, cmd):
        msg = Twist()
        msg.linear.x, msg.angular.z = float(cmd.v), float(cmd.w)
        publish(self.pub_cmd, msg)

    def _report(self, st, snap, message):
        h = self.handle
        if h is None:
            return
        if st is not None and st.state == SUCCEEDED:
            h.set_succeeded(MoveBaseResult(), message)
        elif st is not None and st.state == ABORTED:
            h.set_aborted(MoveBaseResult(), message)
        else:
            h.status_tracker.status.text = message  # the reason travels in the feedback's status
            fb = MoveBaseFeedback()
            if snap.pose is not None:
                fb.base_position = self.goals.pose_msg(snap.pose)
            h.publish_feedback(fb)
            return
        self.handle = None
        self.stop_cycles = self.cfg.stop_cycles

    def _publish_plans(self, st):
        stamp = rospy.Time.now()
        if st.plan is not None and st.plan is not self.last_plan:
            self.last_plan = st.plan
            self.pub_global_plan.publish(path_msg(st.plan, self.cfg.global_frame, stamp, self.navigator.goal[2]
                                                  if self.navigator.goal else None))
        if st.local_plan is not None and len(st.local_plan):
            self.pub_local_plan.publish(path_msg(st.local_plan, self.cfg.global_frame, stamp))

    def _publish_stats(self, st, state, message, snap, t_pub, cycle_time):
        m = NavigationStats()
        m.header.stamp = rospy.Time.from_sec(t_pub)
        m.latency = t_pub - snap.newest_stamp if snap.newest_stamp > 0 else 0.0
        info = st.info if st is not None else {}
        m.solve_time = st.solve_time if st is not None else 0.0
        m.encode_time = float(info.get("time_encode", 0.0) or 0.0)
        m.cycle_time = cycle_time
        m.iterations = int(info.get("iterations", 0) or 0)
        m.missed_cycles = self.clock.missed
        m.fallback = info.get("ok", True) is False
        m.state, m.message = state, message
        m.planner_status = st.planner_status if st is not None else ""
        publish(self.pub_stats, m)

    def on_diagnostics(self, stat):
        message, level, state = self.status
        stat.summary(level, message)
        stat.add("state", state)
        stat.add("local planner", self.cfg.base_local_planner)
        stat.add("global planner", self.cfg.base_global_planner)
        stat.add("missed cycles", str(self.clock.missed))
        stat.add("rejected inputs", str(self.rejections.count))
        return stat


def main():
    rospy.init_node("move_base")
    try:
        cfg, nav_cfg = read_config(rospy.get_param("~", {}), rospy.get_name())
        node = NavigationNode(cfg, nav_cfg)
    except Exception as exc:  # a bad parameter, plugin or file: say which and exit non-zero
        rospy.logfatal("%s: %s" % (rospy.get_name(), exc))
        raise SystemExit(2)
    rospy.spin()
    return node
