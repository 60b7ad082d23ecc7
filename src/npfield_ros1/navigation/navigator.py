"""The move_base state machine, ROS-free: a goal in, one velocity command per control
cycle out.

PLANNING -> CONTROLLING -> SUCCEEDED, with RECOVERING between failures and ABORTED (with
the reason) when the recovery behaviours are spent. The caller (the ROS node, a test)
calls :meth:`Navigator.step` at ``controller_frequency`` with the newest inputs, all in
the map frame; a missing input stops the robot for that cycle and counts against the
patience of the state it is in.
"""

import math
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from npfield_ros1.geometry import ObstacleSet
from npfield_ros1.geometry.path import wrap_angle
from npfield_ros1.navigation.config import NavigatorConfig
from npfield_ros1.navigation.errors import NavigationError
from npfield_ros1.navigation.grids import goal_problem, overlay, with_people
from npfield_ros1.navigation.recovery import STOP, make_behaviors
from npfield_ros1.planners.base import RobotState, VelocityCommand, World

IDLE, PLANNING, CONTROLLING, RECOVERING, SUCCEEDED, ABORTED = (
    "IDLE", "PLANNING", "CONTROLLING", "RECOVERING", "SUCCEEDED", "ABORTED")
ACTIVE = (PLANNING, CONTROLLING, RECOVERING)
FINAL_TURN_SPEED = 0.6  # rad/s of the navigator's own turn to the goal heading: the plugins' turn speed
FAILED_STATUSES = ("solver_failed", "unsafe_plan", "failed", "error")  # status prefixes of a failed cycle


@dataclass
class NavStatus:
    """What one cycle did (for feedback, diagnostics and ~stats)."""

    state: str = IDLE
    message: str = ""
    plan: Optional[np.ndarray] = None  # (N, 2) current global plan
    local_plan: Optional[np.ndarray] = None  # (K, >=2) the local planner's predicted poses
    planner_status: str = ""  # the local plugin's info['status']
    solve_time: float = 0.0  # s spent in the plugin this cycle
    info: dict = field(default_factory=dict)


def _valid_cycle(cmd, info) -> bool:
    if cmd is None or not (math.isfinite(cmd.v) and math.isfinite(cmd.w)):
        return False
    if "safe" in info:
        # A plugin that checks what it sends (the MPC: a fallback or an escape that passed
        # the safety check) gave a valid command; standing still for good is caught by
        # the oscillation timer instead.
        return bool(info["safe"])
    if info.get("ok", True) is False:
        return False
    return not str(info.get("status", "")).startswith(FAILED_STATUSES)


class Navigator:
    def __init__(self, cfg: NavigatorConfig, global_planner, local_planner,
                 clear_costmaps: Optional[Callable[[], None]] = None, clock=None, planner_pool=None):
        self.cfg = cfg
        self.global_planner, self.local_planner = global_planner, local_planner
        # An Executor to make global plans on while the cycles go on stopping the robot
        # (move_base's planner thread: a footprint-aware plan takes longer than a control
        # period); None: inside the cycle (the benchmark, whose runs must not depend on
        # the machine's speed).
        self.planner_pool = planner_pool
        self._pending = None  # the Future of the plan being made on planner_pool
        self._walker_near = ""  # this cycle: why the recovery behaviours are held off ("": they are not)
        self._standing = []  # this cycle's standing people (MovingObstacles)
        self.behaviors = make_behaviors(cfg.recovery_behaviors, cfg.recovery, cfg.footprint, clear_costmaps)
        self.clock = clock  # perf_counter-like, for the solve time; None: time.perf_counter
        self.compute_time = 0.0  # s the local planner's last cycle took (a command's delay when none is given)
        self.goal = None
        self.state, self.message = IDLE, "no goal"
        self.plan = None
        self._reset(0.0)

    # -- goals ------------------------------------------------------------------------------
    def set_goal(self, goal, now: float) -> None:
        """A new goal (x, y, yaw) in the map frame; replaces (preempts) the current one."""
        try:
            g = tuple(float(v) for v in goal)
        except (TypeError, ValueError):
            raise NavigationError("goal: expected (x, y, yaw), got %r" % (goal,)) from None
        if len(g) != 3 or not all(math.isfinite(v) for v in g):
            raise NavigationError("goal: (x, y, yaw) must be three finite numbers, got %r" % (goal,))
        self.goal = g
        self._reset(now)
        self.state, self.message = PLANNING, "planning"

    def cancel(self, reason: str = "cancelled") -> None:
        self.goal, self.plan = None, None
        self.state, self.message = IDLE, reason
        self._reset(0.0)

    def hold(self, now: float) -> None:
        """A cycle without usable input (the caller stopped the robot): the patience and
        oscillation timers do not run while the inputs are missing."""
        if self._last_step is not None and self.active:
            dt = max(0.0, now - self._last_step)
            self.plan_start += dt
            self.last_valid_control += dt
            self.osc_time += dt
            if self.behavior is not None:
                self.behavior.t0 += dt
        self._last_step = now

    @property
    def active(self) -> bool:
        return self.state in ACTIVE

    def _reset(self, now: float) -> None:
        self.plan = None
        self.plan_start = now  # when the current planning phase began
        self.last_plan_time = -math.inf
        self.planning_retries = 0
        self.last_valid_control = now
        self.osc_ref, self.osc_time = None, now
        self.recovery_index, self.recovery_trigger, self.recovery_reason = 0, None, ""
        self.behavior = None
        self._last_step = None
        self._pending = None  # a plan for the previous goal is not used (its thread finishes it)

    # -- one control cycle ----------------------------------------------------------------
    def step(self, now: float, pose, velocity=(0.0, 0.0), global_grid=None, local_grid=None,
             obstacles: Optional[ObstacleSet] = None, local_pose=(0.0, 0.0, 0.0), delay: Optional[float] = None):
        """(VelocityCommand, NavStatus). pose (x, y, yaw) and obstacles in the map frame;
        ``local_grid`` in its own frame, whose pose in the map frame is ``local_pose``.
        ``delay``: s until this cycle's command reaches the base (the plugin's World.delay);
        None: the local planner's last compute time, which is what delays it on a robot."""
        self._last_step = now
        if not self.active:
            return STOP, self._status()
        if pose is None or not all(math.isfinite(float(v)) for v in list(pose) + list(velocity)):
            return STOP, self._status("waiting for a finite robot pose and velocity")
        pose = tuple(float(v) for v in pose)
        obstacles = obstacles if obstacles is not None else ObstacleSet()
        self._walker_near = self._near_walker(pose, obstacles)
        world_grid = None
        if global_grid is not None:
            world_grid = global_grid if local_grid is None else overlay(global_grid, local_grid, local_pose)
        if self.state == PLANNING:
            return self._planning(now, pose, global_grid)
        # Standing people, whom a recovery's rotation or back-up is checked against.
        self._standing = [o for o in obstacles.obstacles if o.speed < self.cfg.recovery_still_speed]
        if self.state == RECOVERING:
            return self._recovering(now, pose, world_grid)
        return self._controlling(now, pose, velocity, global_grid, local_grid, world_grid, obstacles,
                                 self.compute_time if delay is None else delay)

    def _status(self, note: str = "", **kw) -> NavStatus:
        msg = self.message if not note else ("%s: %s" % (self.message, note) if self.message else note)
        return NavStatus(self.state, msg, self.plan, **kw)

    def _planning(self, now, pose, grid):
        if grid is None:
            if now - self.plan_start > self.cfg.planner_patience:
                return self._recover(now, pose, None, "no global costmap within planner_patience (%.1f s)"
                                     % self.cfg.planner_patience)
            return STOP, self._status("waiting for the global costmap")
        problem = goal_problem(grid, self.goal)
        if problem:
            return self._abort(problem)
        made = self._plan(grid, pose)
        if made is None:  # still being made on the planner's thread
            return STOP, self._status()
        res, ok, message = made
        self.last_plan_time = now
        if ok:
            try:
                self._set_plan(res.path)
            except Exception as exc:
                ok, message = False, "local planner refused the plan: %s" % exc
        if ok:
            self.state, self.message = CONTROLLING, "following the plan"
            self.last_valid_control = now
            self.osc_ref, self.osc_time = pose, now
            if self.recovery_trigger == PLANNING:
                self.recovery_index = 0
            return STOP, self._status()
        self.planning_retries += 1
        too_many = 0 <= self.cfg.max_planning_retries < self.planning_retries
        if too_many or now - self.plan_start >= self.cfg.planner_patience:
            return self._recover(now, pose, grid, "no plan within planner_patience (%.1f s): %s"
                                 % (self.cfg.planner_patience, message), PLANNING)
        return STOP, self._status("plan failed (%s), retrying" % message)

    def _set_plan(self, path):
        self.plan = np.asarray(path, dtype=np.float64)
        set_plan_with_yaw(self.local_planner, self.plan, self.goal[2])

    def _goal_reached(self, state: RobotState) -> bool:
        g = self.goal
        if math.hypot(state.x - g[0], state.y - g[1]) > self.cfg.xy_goal_tolerance:
            return False
        if abs(float(wrap_angle(state.theta - g[2]))) > self.cfg.yaw_goal_tolerance:
            return False
        try:
            return bool(self.local_planner.is_goal_reached(state))
        except Exception:
            return True  # the navigator's own test above already holds

    def _final_turn(self, state: RobotState):
        """A plugin that says the goal is reached without its heading (one that was not
        given it) leaves the last turn to the navigator: in place, towards the goal yaw."""
        g = self.goal
        if math.hypot(state.x - g[0], state.y - g[1]) > self.cfg.xy_goal_tolerance:
            return None
        try:
            if not self.local_planner.is_goal_reached(state):
                return None
        except Exception:
            return None
        err = float(wrap_angle(g[2] - state.theta))
        w = max(-FINAL_TURN_SPEED, min(FINAL_TURN_SPEED, 1.5 * err))
        return VelocityCommand(0.0, w)

    def _controlling(self, now, pose, velocity, global_grid, local_grid, world_grid, obstacles, delay):
        c = self.cfg
        if c.planner_frequency > 0 and global_grid is not None and now - self.last_plan_time >= 1.0 / c.planner_frequency:
            self._replan(now, pose, global_grid)
        state = RobotState(pose[0], pose[1], pose[2], float(velocity[0]), float(velocity[1]))
        if self._goal_reached(state):
            self.state, self.message = SUCCEEDED, "goal reached"
            return STOP, self._status()
        turn = self._final_turn(state)
        if turn is not None:
            self.last_valid_control = now
            return turn, self._status("turning to the goal heading")
        cmd, info, dt = None, {}, 0.0
        if local_grid is None or world_grid is None:
            note = "waiting for the %s costmap" % ("local" if local_grid is None else "global")
        else:
            t0 = _clock(self.clock)
            try:
                cmd, info = self.local_planner.compute_velocity_commands(state, World(world_grid, obstacles, now, delay))
                note = ""
            except Exception as exc:  # the plugin failed this cycle: stop, count it, keep going
                cmd, note = None, "local planner raised %s: %s" % (type(exc).__name__, exc)
            dt = _clock(self.clock) - t0
            self.compute_time = dt
        status = str(info.get("status", "")) if info else ""
        if _valid_cycle(cmd, info) and not note:
            self.last_valid_control = now
            if self.recovery_trigger == CONTROLLING:
                self.recovery_index = 0
        else:
            note = note or "no valid command (%s)" % status
            if now - self.last_valid_control > c.controller_patience and not self._held(now, pose):
                return self._recover(now, pose, world_grid, "no valid control within controller_patience (%.1f s): %s"
                                     % (c.controller_patience, note), CONTROLLING)
        # Oscillation: no oscillation_distance of progress within oscillation_timeout. A
        # quarter turn counts as progress too: turning to a heading behind is not being stuck.
        if self.osc_ref is None or math.hypot(pose[0] - self.osc_ref[0], pose[1] - self.osc_ref[1]) >= c.oscillation_distance \
                or abs(float(wrap_angle(pose[2] - self.osc_ref[2]))) >= 0.5 * math.pi:
            self.osc_ref, self.osc_time = pose, now
            if self.recovery_trigger == "OSCILLATING":
                self.recovery_index = 0
        elif c.oscillation_timeout > 0 and now - self.osc_time > c.oscillation_timeout and not self._held(now, pose):
            return self._recover(now, pose, world_grid, "oscillating: moved less than %.2f m in %.1f s"
                                 % (c.oscillation_distance, c.oscillation_timeout), "OSCILLATING")
        if cmd is None or not (math.isfinite(cmd.v) and math.isfinite(cmd.w)):
            cmd = STOP
        predicted = info.get("predicted") if info else None
        return VelocityCommand(float(cmd.v), float(cmd.w)), self._status(
            note, local_plan=None if predicted is None else np.asarray(predicted), planner_status=status,
            solve_time=dt, info=info or {})

    def _replan(self, now, pose, grid):
        """Periodic re-planning while controlling: a failure keeps the current plan."""
        made = self._plan(grid, pose)
        if made is None:
            return
        self.last_plan_time = now
        res, ok, _ = made
        if ok:
            try:
                self._set_plan(res.path)
            except Exception:
                pass  # the current plan stays valid; a persistent failure shows up in the controller

    def make_plan(self, grid, start, goal):
        """The global planner's PlanResult from ``start`` to ``goal`` (a make_plan service),
        on the planner's thread when there is one, so that it never runs twice at once."""
        if self.planner_pool is None:
            return self.global_planner.make_plan(grid, start, goal)
        return self.planner_pool.submit(self.global_planner.make_plan, grid, start, goal).result()

    def _plan(self, grid, pose):
        """(PlanResult or None, ok, message) of a plan to the goal from ``pose``; None while
        it is being made on planner_pool (asked for on the first call)."""
        if self.planner_pool is None:
            return _make_plan(self.global_planner, grid, pose, self.goal)
        if self._pending is None:
            self._pending = self.planner_pool.submit(_make_plan, self.global_planner, grid, pose, self.goal)
        if not self._pending.done():
            return None
        made, self._pending = self._pending.result(), None
        return made

    def _near_walker(self, pose, obstacles) -> str:
        """A note naming the nearest moving tracked walker within recovery_walker_range,
        which holds the recovery behaviours off, else "". Standing people do not: they are
        obstacles in the grid the behaviours check (``with_people``)."""
        c = self.cfg
        near = [math.hypot(o.x - pose[0], o.y - pose[1]) for o in obstacles.obstacles if o.speed >= c.recovery_still_speed]
        near = [d for d in near if d < c.recovery_walker_range]
        return "recovery held off: a walker %.1f m away" % min(near) if near else ""

    def _held(self, now, pose) -> bool:
        """With a walker near, no recovery behaviour moves the robot: the local planner,
        which evades walkers, goes on, and the patience and oscillation timers start again."""
        if not (self._walker_near and self.cfg.recovery_behavior_enabled and self.plan is not None):
            return False
        self.last_valid_control = now
        self.osc_ref, self.osc_time = pose, now
        return True

    def _recover(self, now, pose, grid, reason, trigger=None):
        if self._walker_near and self.cfg.recovery_behavior_enabled and trigger == PLANNING:
            # No plan yet and a walker near: plan again rather than rotate or back up.
            self.plan_start, self.planning_retries = now, 0
            return STOP, self._status(self._walker_near)
        self.recovery_trigger, self.recovery_reason = trigger, reason
        if self.cfg.recovery_behavior_enabled and self.recovery_index < len(self.behaviors):
            self.behavior = self.behaviors[self.recovery_index]
            self.recovery_index += 1
            self.behavior.start(now, pose, grid if grid is None else with_people(grid, self._standing))
            self.state, self.message = RECOVERING, "%s; recovery %s" % (reason, self.behavior.name)
            return STOP, self._status()
        tried = len(self.behaviors) if self.cfg.recovery_behavior_enabled else 0
        return self._abort(reason + ("; after %d recovery behaviour%s" % (tried, "s" if tried > 1 else "") if tried else ""))

    def _recovering(self, now, pose, grid):
        if self._walker_near and self.cfg.recovery_behavior_enabled:
            # A walker came near during the behaviour: it stops (to be tried again later)
            # and the local planner, which evades walkers, takes over again (or, without a
            # plan, planning does).
            self.behavior, self.recovery_index = None, max(0, self.recovery_index - 1)
            if self.plan is not None and self.recovery_trigger != PLANNING:
                self.state, self.message = CONTROLLING, "following the plan"
                self._held(now, pose)
            else:
                self.state, self.message = PLANNING, "planning"
                self.plan_start, self.planning_retries = now, 0
            return STOP, self._status(self._walker_near)
        cmd, done = self.behavior.step(now, pose, grid if grid is None else with_people(grid, self._standing))
        if not done:
            return cmd, self._status()
        note = self.behavior.note
        self.behavior = None
        self.state, self.message = PLANNING, "replanning after recovery (%s)" % note
        self.plan_start, self.planning_retries = now, 0
        return STOP, self._status()

    def _abort(self, reason):
        self.state, self.message = ABORTED, reason
        return STOP, self._status()


def _make_plan(planner, grid, pose, goal):
    try:
        res = planner.make_plan(grid, pose, goal)
        return res, bool(res.success), res.message
    except Exception as exc:  # a planner bug is a failed plan, never a dead node
        return None, False, "global planner raised %s: %s" % (type(exc).__name__, exc)


def _clock(clock):
    import time

    return (clock or time.perf_counter)()


def set_plan_with_yaw(planner, path, goal_yaw):
    """``set_plan(path, goal_yaw)``; a plugin whose set_plan takes no heading gets the
    path alone (the navigator's own goal test still requires the heading)."""
    try:
        planner.set_plan(path, goal_yaw=goal_yaw)
    except TypeError as exc:
        if "goal_yaw" not in str(exc):
            raise
        planner.set_plan(path)
