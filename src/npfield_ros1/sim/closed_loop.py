"""One closed-loop episode: a global path, then the local planner called every control
period, its cmd_vel executed by a Husky base through the shim's limits (the controller's
acceleration ramps and watchdog at 50 Hz), with walkers moving and an exact contact check
at every 20 ms physics step.

Compute time counts (``latency="measured"``): a command computed in c seconds takes
effect c seconds later (at the first physics step after it is ready; the previous
command holds meanwhile), and a cycle that overruns the control period delays the next
one. ``latency="ignore"`` applies every command at the instant the planner was called;
a number of seconds (``latency="0.05"``) delays every command by that much instead of
its compute time: the delay of a real robot, without the machine's load in the result.

A contact is any overlap of the exact footprint polygon with an occupied cell's square
(unknown counts as occupied), with the outside of the map, or with a walker's box.
"""

import math
import time
from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np

from npfield_ros1.config import ConfigError
from npfield_ros1.geometry import MovingObstacle, ObstacleSet, transform_points, validate_polygon, wrap_angle
from npfield_ros1.husky import HuskyShim, HuskyShimConfig
from npfield_ros1.maps import GridMap
from npfield_ros1.planners import RobotState, World, create_planner
from npfield_ros1.potential import StaticContact
from npfield_ros1.sim.perception import TruthPerception


WALKING = 0.2  # m/s: a walker faster than this walks (the tracker's standing tracks are slower)


def command_delay(latency: str, what: str = "latency") -> Optional[float]:
    """The fixed delay [s] of every command under ``latency`` (0 for ignore), or None
    for measured (each command's own compute time)."""
    if latency == "measured":
        return None
    if latency == "ignore":
        return 0.0
    try:
        d = float(latency)
    except (TypeError, ValueError):
        d = float("nan")
    if not (math.isfinite(d) and 0.0 <= d <= 1.0):
        raise ConfigError("%s must be measured, ignore or a delay in seconds within [0, 1], got %r" % (what, latency))
    return d


@dataclass
class EpisodeConfig:
    control_period: float = 0.1  # s, move_base's controller_frequency 10 Hz
    physics_rate: float = 50.0  # Hz, the base controller's loop (husky_velocity_controller)
    latency: str = "measured"  # measured: compute time delays commands; ignore: commands act at once; "0.05": that many s
    max_time: float = 60.0  # s before a time-out
    goal_xy_tolerance: float = 0.2  # m, Husky's move_base xy_goal_tolerance
    goal_yaw_tolerance: Optional[float] = 0.3  # rad; None: position only
    stop_on_collision: bool = True  # a run ends at its first contact
    clearance_reach: float = 1.0  # m: clearances are exact up to this (the safety distance is a minimum)
    track_match: float = 1.0  # m: a walker counts as told to the planner when a given obstacle is this close to it
    track_memory: float = 1.0  # s: ... within this long before a contact (else the contact was with an untracked walker)
    stuck_window: float = 15.0  # s: a time-out is "stuck" when the robot moved < stuck_distance in it
    stuck_distance: float = 0.3  # m
    base: HuskyShimConfig = field(default_factory=HuskyShimConfig)  # the limits the base enforces

    def __post_init__(self):
        command_delay(self.latency, "episode.latency")
        if not (self.control_period > 0 and self.physics_rate > 0 and self.max_time > 0):
            raise ConfigError("episode: control_period, physics_rate and max_time must be positive")
        if not self.goal_xy_tolerance > 0 or (self.goal_yaw_tolerance is not None and not self.goal_yaw_tolerance > 0):
            raise ConfigError("episode: goal tolerances must be positive")


@dataclass
class EpisodeResult:
    success: bool  # goal reached without collision
    collided: bool
    time: float  # s simulated
    min_clearance_obstacles: float  # m, footprint to the nearest walker over the run (capped at clearance_reach)
    min_clearance_static: float  # m, footprint to the nearest occupied square or the map's outside
    path_length: float  # m driven
    trajectory: np.ndarray  # (T, 6) t, x, y, theta, v, w at every control call and at the end
    latencies: List[float] = field(default_factory=list)  # s of compute per planner call
    message: str = ""  # goal reached | collision with wall/walker/map edge | timeout (stuck at ...) | no path
    outcome: str = ""  # goal | collision | timeout | no_path
    collision_with: str = ""  # wall | map_edge | walker
    collision_speed: float = math.nan  # m/s of the robot at its contact
    statuses: List[str] = field(default_factory=list)  # the planner's status per call
    # A walker contact: whether the planner had been told of that walker within track_memory
    # before it (False: a walker it never knew of, e.g. one coming from the laser's blind
    # spot behind), and the walker centre's bearing in the robot frame (0 ahead, +-180 behind).
    collision_tracked: Optional[bool] = None
    collision_bearing: float = math.nan  # deg
    # s: when the planner was first told of the walker in contact while it walked (nan:
    # never); the benchmark's avoidability test starts there
    collision_first_told: float = math.nan
    collision_time: float = math.nan  # s of the first contact

    @property
    def safety_distance(self) -> float:
        """m: the footprint's smallest clearance to static and moving obstacles (0 at contact)."""
        return min(self.min_clearance_obstacles, self.min_clearance_static)


class ConstantVelocity:
    """A MovingObstacle given at t = 0 as a walker: ``obstacle(t)``."""

    def __init__(self, o: MovingObstacle):
        self.o = o

    def obstacle(self, t: float) -> MovingObstacle:
        o = self.o
        return MovingObstacle(o.x + o.vx * t, o.y + o.vy * t, o.theta, o.vx, o.vy, o.length, o.width, o.id)


def _walkers(walkers):
    return [ConstantVelocity(w) if isinstance(w, MovingObstacle) else w for w in walkers]


def _outside(grid: GridMap, poly: np.ndarray) -> bool:
    h, w = grid.shape
    lo = np.asarray(grid.origin)
    hi = lo + np.array([w, h]) * grid.resolution
    return bool(np.any(poly < lo) or np.any(poly > hi))


def simulate(local_planner, grid: GridMap, start, goal, walkers, footprint, global_path,
             cfg: EpisodeConfig = EpisodeConfig(), perception=None, clock=time.perf_counter) -> EpisodeResult:
    """Drive from ``start`` (x, y, yaw) to ``goal`` (x, y[, yaw]) along ``global_path``.

    walkers: objects with ``obstacle(t) -> MovingObstacle`` (``sim.walkers.Walker``) or
    MovingObstacles at t = 0 moving at constant velocity. perception: what the planner is
    told about them (``sim.perception``; default the true states).
    """
    poly = validate_polygon(footprint)
    walkers = _walkers(walkers)
    perception = perception if perception is not None else TruthPerception(walkers)
    contact = StaticContact(grid, cfg.clearance_reach)
    shim = HuskyShim(cfg.base)
    goal = [float(v) for v in goal]
    if len(goal) >= 3 and cfg.goal_yaw_tolerance is not None:
        local_planner.set_plan(global_path, goal_yaw=goal[2])  # the planner is told what is tested
    else:
        local_planner.set_plan(global_path)
    dt_p = 1.0 / cfg.physics_rate
    ticks_per_call = max(1, int(round(cfg.control_period / dt_p)))
    fixed_delay = command_delay(cfg.latency)
    x, y, th = (float(v) for v in start[:3])
    v = w = 0.0
    traj, lat, statuses = [], [], []
    min_obs = min_static = cfg.clearance_reach
    dist = 0.0
    pending = []  # (tick at which it acts, v, w)
    next_call = 0
    outcome, what, speed_at = "timeout", "", math.nan
    abort_reason = ""
    n_ticks = int(round(cfg.max_time / dt_p))
    hist = []  # (t, x, y) per call, for the stuck test
    told_at = [-math.inf] * len(walkers)  # per walker: the last call whose obstacles held it
    first_told = [math.nan] * len(walkers)  # per walker: the first such call while it walked
    tracked, bearing, contact_first_told, t_contact = None, math.nan, math.nan, math.nan

    def ticks(seconds):  # physics steps until a command computed for that long acts (the first one after it)
        return int(math.ceil(seconds / dt_p - 1e-9))

    def clearances(k):
        fp = transform_points(poly, (x, y, th))
        obs = ObstacleSet([wk.obstacle(k * dt_p) for wk in walkers])
        d_obs = float(obs.footprint_distances(fp[None], [0.0])[0]) if len(obs) else math.inf
        return contact.distance(fp), min(d_obs, cfg.clearance_reach), fp  # contact: the outside is a wall too

    for k in range(n_ticks + 1):
        t = k * dt_p
        d_static, d_obs, fp = clearances(k)
        min_static, min_obs = min(min_static, d_static), min(min_obs, d_obs)
        if d_static <= 0.0 or d_obs <= 0.0:
            if not what:
                what = "walker" if d_obs <= 0.0 else ("map_edge" if _outside(grid, fp) else "wall")
                speed_at, t_contact = v, t
                if what == "walker":
                    i_w, tracked, bearing = _contact_walker(walkers, told_at, t, (x, y, th), fp, cfg.track_memory)
                    contact_first_told = first_told[i_w]
            if cfg.stop_on_collision:
                outcome = "collision"
                break
        if math.hypot(x - goal[0], y - goal[1]) <= cfg.goal_xy_tolerance and (
                cfg.goal_yaw_tolerance is None or len(goal) < 3
                or abs(wrap_angle(th - goal[2])) <= cfg.goal_yaw_tolerance):
            outcome = "goal"
            break
        if k == next_call:
            state = RobotState(x, y, th, v, w)
            seen = perception.observe(t, (x, y, th))
            _note_told(walkers, seen, t, told_at, first_told, cfg.track_match)
            # The delay this command will have, as the planner can know it: the fixed one,
            # else the last cycle's compute time (the physics step it acts at included).
            expect = ticks(fixed_delay if fixed_delay is not None else (lat[-1] if lat else 0.0)) * dt_p
            t0 = clock()
            cmd, info = local_planner.compute_velocity_commands(state, World(grid, seen, t, expect))
            c = clock() - t0
            lat.append(c)
            statuses.append(str(info.get("status", "")))
            if info.get("aborted"):  # a navigator gave the goal up (its reason is the message)
                outcome, abort_reason = "aborted", str(info["aborted"])
                break
            traj.append([t, x, y, th, v, w])
            hist.append((t, x, y))
            delay = ticks(c if fixed_delay is None else fixed_delay)
            pending.append((k + delay, float(cmd.v), float(cmd.w)))
            next_call = k + max(ticks_per_call, delay)
        else:
            perception.tick(t, (x, y, th))
        while pending and pending[0][0] <= k:
            _, cv, cw = pending.pop(0)
            shim.on_command(cv, cw, t)
        v, w = shim.update(t + dt_p)
        if abs(w) < 1e-9:
            nx, ny, nth = x + v * dt_p * math.cos(th), y + v * dt_p * math.sin(th), th
        else:
            nth = th + w * dt_p
            nx, ny = x + v / w * (math.sin(nth) - math.sin(th)), y - v / w * (math.cos(nth) - math.cos(th))
        dist += math.hypot(nx - x, ny - y)
        x, y, th = nx, ny, math.atan2(math.sin(nth), math.cos(nth))
    t_end = k * dt_p
    traj.append([t_end, x, y, th, v, w])
    collided = bool(what)
    if outcome == "goal":
        message = "goal reached" + (" after a contact with the %s" % what if collided else "")
    elif outcome == "aborted":
        message = "aborted at (%.1f, %.1f): %s" % (x, y, abort_reason)
    elif outcome == "collision":
        message = "collision with %s at %.2f m/s" % (what.replace("_", " "), speed_at)
    else:
        recent = [(hx, hy) for ht, hx, hy in hist if ht >= t_end - cfg.stuck_window]
        moved = math.hypot(x - recent[0][0], y - recent[0][1]) if recent else 0.0
        message = "timeout, %s at (%.1f, %.1f)" % ("stuck" if moved < cfg.stuck_distance else "moving", x, y)
        if collided:
            message += " after a contact with the %s" % what
    return EpisodeResult(outcome == "goal" and not collided, collided, t_end, min_obs, min_static, dist,
                         np.array(traj), lat, message, outcome, what, speed_at, statuses, tracked, bearing,
                         contact_first_told, t_contact)


def _note_told(walkers, seen, t, told_at, first_told, match) -> None:
    """Mark the walkers that the obstacles given to the planner at time ``t`` hold."""
    if not len(seen):
        return
    given = np.array([[o.x, o.y] for o in seen.obstacles])  # (M, 2)
    for i, wk in enumerate(walkers):
        o = wk.obstacle(t)
        if np.min(np.hypot(given[:, 0] - o.x, given[:, 1] - o.y)) <= match:
            told_at[i] = t
            # The first call that held it while it walked: a standing person's setting off
            # is no prediction's to know, so the avoidability test starts there.
            if math.isnan(first_told[i]) and math.hypot(o.vx, o.vy) > WALKING:
                first_told[i] = t


def _contact_walker(walkers, told_at, t, pose, fp, memory):
    """(index of the walker in contact, whether the planner knew of it, its bearing [deg]
    from the robot)."""
    d = [float(ObstacleSet([wk.obstacle(t)]).footprint_distances(fp[None], [0.0])[0]) for wk in walkers]
    i = int(np.argmin(d))
    o = walkers[i].obstacle(t)
    bearing = math.degrees(wrap_angle(math.atan2(o.y - pose[1], o.x - pose[0]) - pose[2]))
    return i, t - told_at[i] <= memory, bearing


def run_episode(local_planner, grid: GridMap, start, goal, obstacles: List[MovingObstacle], footprint,
                dt: float = 0.1, max_time: float = 60.0, global_path=None, stop_on_collision: bool = True,
                latency: str = "ignore", goal_yaw_tolerance: Optional[float] = None,
                goal_xy_tolerance: float = 0.25) -> EpisodeResult:
    """Theta* from ``start`` to ``goal`` (x, y), then :func:`simulate` with the true
    obstacle states; compute time ignored by default (deterministic)."""
    poly = validate_polygon(footprint)
    if global_path is None:
        gp = create_planner("npfield_ros1/ThetaStar", {"robot_width": float(np.ptp(poly[:, 1])),
                                                       "footprint_path": {"footprint": poly.tolist()}})
        plan = gp.make_plan(grid, start, goal)
        if not plan.success:
            return EpisodeResult(False, False, 0.0, math.inf, math.inf, 0.0, np.zeros((0, 6)), message=plan.message,
                                 outcome="no_path")
        global_path = plan.path
    cfg = EpisodeConfig(control_period=dt, max_time=max_time, stop_on_collision=stop_on_collision, latency=latency,
                        goal_yaw_tolerance=goal_yaw_tolerance, goal_xy_tolerance=goal_xy_tolerance)
    return simulate(local_planner, grid, start, goal, obstacles, footprint, global_path, cfg)
