"""Offline replay of a recorded run without a ROS master: a local planner plugin called at
each recorded control instant on the inputs the navigation node had then.

The bag is streamed once in time order (:mod:`.stream`). Each message updates the newest
state of its input (:mod:`.state`, :mod:`.inputs`); each control instant (a ``move_base/stats`` message
whose state is CONTROLLING, one per control cycle of the recorded node; a bag without
stats: each ``cmd_vel``) calls the plugin on: the global costmap with the local one laid
over it (costmap_2d's full grids with their updates applied; the static map when no
costmap was recorded), the pose from tf (``map <- odom <- base_link``) or odometry, the
velocity from odometry, the tracked obstacles as recorded (or re-estimated by the tracker
from the recorded scans) and the global plan as recorded (re-planned by the global
planner for each goal when none was). What it commands is set against what was
commanded then (the newest recorded ``cmd_vel``).

Deterministic for a bag and a planner: everything is seeded and torch runs on one
thread; the commands, plans and the output bag are the same bit for bit on every run
(only the measured re-plan times differ).
"""

import math
import random
import sys
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import List, Optional

import numpy as np

from npfield_ros1.bag.inputs import stamp_of
from npfield_ros1.bag.state import RecordedState
from npfield_ros1.bag.stream import BagStream
from npfield_ros1.bag.topics import check, find_namespace, register_types, resolve
from npfield_ros1.config import ConfigError
from npfield_ros1.planners.base import plan_dt

OBSTACLE_MODES = ("recorded", "tracker", "none")
COLUMNS = ("t", "stamp", "x", "y", "yaw", "v_recorded", "w_recorded", "v", "w", "replan_s", "replan_recorded_s",
           "clearance_static", "clearance_obstacles", "fallback", "obstacles")


@dataclass
class ReplayConfig:
    planner: str = "npfield_ros1/NPFieldDynamicMLP"  # the local plugin replayed (a registry name)
    global_planner: str = "npfield_ros1/ThetaStar"  # plans only when the bag holds no global plan
    planners_config: str = ""  # planners YAML; empty: the package's config/planners.yaml
    navigation_config: str = ""  # the goal tolerances; empty: the package's config/navigation.yaml
    footprint: str = "husky_folded"  # a name in config/footprints.yaml: the costmaps' footprint, as the node gives it
    obstacles: str = "recorded"  # recorded | tracker (re-estimated from the recorded scans) | none
    ns: str = ""  # robot namespace ("husky1"); empty: the one the bag's navigation topics live under
    global_frame: str = "map"
    base_frame: str = "base_link"  # with a tf_prefix: husky1/base_link
    transform_tolerance: float = 0.5  # s: an older pose or odometry skips the instant (the node stops then too)
    obstacles_timeout: float = 0.5  # s: older tracks are not used (the node's ~obstacles_timeout)
    replan_period: float = 1.0  # s between global planning attempts for a goal without a plan
    seed: int = 0
    max_plans: int = 600  # replayed local plans kept for the figure (one per second of the run): bounded memory

    def __post_init__(self):
        if self.obstacles not in OBSTACLE_MODES:
            raise ConfigError("replay: obstacles must be one of %s, got %r" % (", ".join(OBSTACLE_MODES), self.obstacles))
        if not (self.transform_tolerance > 0 and self.obstacles_timeout > 0 and self.replan_period > 0):
            raise ConfigError("replay: transform_tolerance, obstacles_timeout and replan_period must be > 0")
        if not self.planner or not self.global_frame or not self.base_frame:
            raise ConfigError("replay: planner, global_frame and base_frame must not be empty")


@dataclass
class ReplayResult:
    bag: str
    cfg: ReplayConfig
    rows: np.ndarray  # (N, len(COLUMNS)) one row per replayed instant
    statuses: List[str]  # the plugin's status per row
    plans: List[tuple]  # (t, (K, 3)) replayed local plans, about one per second
    instants: int  # control instants in the bag
    skipped: Counter  # instants not replayed, by reason
    spans: list  # Skipped parts of the bag
    notes: List[str]
    wall_s: float
    grid: object = None  # the last global grid (the figure's background)
    out_bag: Optional[str] = None
    rejected: Counter = field(default_factory=Counter)  # messages refused, by topic
    t_start: float = 0.0  # s, the bag's first message (the spans are told from it)

    def span_lines(self) -> List[str]:
        return [s.describe(self.t_start) for s in self.spans]


def _seed(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed % (1 << 32))
    if "torch" in sys.modules:
        import torch

        torch.manual_seed(seed)
        torch.set_num_threads(1)  # one thread: the same sums in the same order on every run


def _planners(cfg: ReplayConfig):
    from npfield_ros1.config import read_yaml
    from npfield_ros1.geometry.polygon import DEFAULT_FOOTPRINTS, load_footprints
    from npfield_ros1.navigation import NavigatorConfig, create_planners
    from npfield_ros1.resources import config_file

    nav = read_yaml(cfg.navigation_config or config_file("navigation.yaml"))
    xy = float(nav.get("xy_goal_tolerance", NavigatorConfig.xy_goal_tolerance))
    yaw = float(nav.get("yaw_goal_tolerance", NavigatorConfig.yaw_goal_tolerance))
    footprints = load_footprints(DEFAULT_FOOTPRINTS)
    if cfg.footprint not in footprints:
        raise ConfigError("replay: unknown footprint %r (known: %s)" % (cfg.footprint, ", ".join(sorted(footprints))))
    footprint = np.asarray(footprints[cfg.footprint].polygon, dtype=np.float64)
    path = cfg.planners_config or str(config_file("planners.yaml"))
    _seed(cfg.seed)
    g, l = create_planners(cfg.global_planner, cfg.planner, path, xy, yaw, footprint.tolist())
    _seed(cfg.seed)
    return g, l, footprint


class Replayer:
    """Feeds the recorded messages into a :class:`RecordedState` and calls the plugin at
    each control instant."""

    def __init__(self, cfg: ReplayConfig, store, roles: dict, path, total: int, progress: bool):
        self.cfg, self.store, self.roles, self.path = cfg, store, roles, str(path)
        self.state = RecordedState(cfg, roles)
        self.instant_role = "stats" if "stats" in roles else "cmd_vel"
        used = dict(self.state.handlers(), cmd_vel=self._cmd, stats=self._stats)
        self.handlers = {c.id: (fn, role) for role, fn in used.items() for c in roles.get(role, ())}
        self.connections = [c for role in used for c in roles.get(role, ())]
        register_types(store, self.connections, path)  # before the planner loads: a bad bag fails at once
        self.global_planner, self.planner, self.footprint = _planners(cfg)
        self.dt = plan_dt(self.planner)
        self.has_plan, self.need_plan, self.last_plan_try = False, False, -math.inf
        self.cmd = (math.nan, math.nan)  # the newest recorded command
        # The delay the node planned the next command for: its previous cycle's recorded
        # solve time (the navigator's estimate); 0 without recorded stats.
        self.delay = 0.0
        # The node publishes a cycle's cmd_vel just before its ~stats, but the recorder reads
        # them on two connections, so the bag holds either order: a stats instant is paired
        # with the newest command since the previous stats, or else with the next one to come.
        self.cmd_since_stats, self.pending = False, None  # pending: a row waiting for its command
        self.rows, self.statuses, self.plans, self.skipped = [], [], [], Counter()
        self.instants, self.t0, self.last_plan_t = 0, None, -math.inf
        self._contact_key, self._contact = None, None
        self.bar = _progress(total, progress)

    def feed(self, conn, t_ns: int, raw: bytes, out) -> None:
        entry = self.handlers.get(conn.id)
        if entry is None:
            return
        fn, role = entry
        try:
            msg = self.store.deserialize_ros1(raw, conn.msgtype)
        except Exception:  # a message rosbags cannot decode: refused, as the node refuses malformed input
            self.state.rejected[conn.topic] += 1
            if role == self.instant_role:
                self._instant_seen()
                self.skipped["undecodable %s" % role] += 1
            return
        done = fn(msg, 1e-9 * t_ns)
        self._plans()
        if done is not None and out is not None:
            v, w, plan, stamp = done
            out.write_command(t_ns, v, w)
            if len(plan):
                out.write_plan(t_ns, stamp, self.cfg.global_frame, plan)

    def _plans(self):
        """A recorded global plan goes to the plugin as the node gave it; a goal without
        recorded plans is planned for at the next instant."""
        from npfield_ros1.navigation import set_plan_with_yaw

        st = self.state
        if st.new_plan is not None:
            path, yaw = st.new_plan
            st.new_plan = None
            try:
                set_plan_with_yaw(self.planner, path, yaw)
                self.has_plan = True
            except Exception:  # a plan the plugin refuses: the navigator counts it as a failed plan
                st.rejected[self.roles["global_plan"][0].topic] += 1
        if st.new_goal:
            st.new_goal = False
            if "global_plan" not in self.roles:
                self.need_plan, self.last_plan_try = True, -math.inf

    def _cmd(self, m, t):
        self.cmd = (float(m.linear.x), float(m.angular.z))
        if self.instant_role == "cmd_vel":
            off = self.state.offset
            return self._instant(t, t + off if off is not None else t, None)
        if self.pending is not None:  # this cycle's command, read after its stats
            i, self.pending = self.pending, None
            row = list(self.rows[i])
            row[COLUMNS.index("v_recorded")], row[COLUMNS.index("w_recorded")] = self.cmd
            self.rows[i] = tuple(row)
        else:
            self.cmd_since_stats = True
        return None

    def _stats(self, m, t):
        self.state.clock(stamp_of(m.header), t)
        recorded, self.pending = self.cmd_since_stats, None
        self.cmd_since_stats = False
        if m.state != "CONTROLLING":
            self._instant_seen()
            self.skipped["recorded state %s" % m.state] += 1
            return None
        n = len(self.rows)
        done = self._instant(t, stamp_of(m.header), float(m.solve_time), recorded)
        if not recorded and len(self.rows) > n:
            self.pending = n
        return done

    def _instant_seen(self):
        self.instants += 1
        self.bar.update(1)

    def _skip(self, reason):
        self.skipped[reason] += 1
        return None

    def _instant(self, t, now, recorded_solve, recorded=True):
        """One control cycle on the state at bag time ``t`` (``now``: the node's clock);
        ``recorded``: whether the cycle's recorded command has been read (else filled in
        later). Returns (v, w, predicted (K, 3), now), None when it is not replayed."""
        from npfield_ros1.geometry import ObstacleSet
        from npfield_ros1.planners import RobotState, VelocityCommand, World

        self._instant_seen()
        st = self.state
        pose = st.pose(now)
        if isinstance(pose, str):
            return self._skip(pose)
        vel = st.velocity(now, pose)
        if isinstance(vel, str):
            return self._skip(vel)
        grid = st.world_grid()
        if isinstance(grid, str):
            return self._skip(grid)
        if self.need_plan and not self._global_plan(now, pose):
            return self._skip("no global plan (the global planner found none)")
        if not self.has_plan:
            return self._skip("no global plan yet")
        obstacles = ObstacleSet(st.current_obstacles(now))
        t_start = time.perf_counter()
        try:
            cmd, info = self.planner.compute_velocity_commands(RobotState(pose[0], pose[1], pose[2], vel[0], vel[1]),
                                                               World(grid, obstacles, now, self.delay))
        except Exception as exc:  # as the navigator: a failing cycle stops the robot and is counted
            cmd, info = VelocityCommand(0.0, 0.0), {"status": "error: %s: %s" % (type(exc).__name__, exc)}
        solve = time.perf_counter() - t_start
        if recorded_solve is not None and math.isfinite(recorded_solve) and recorded_solve >= 0:
            self.delay = recorded_solve
        pred = info.get("predicted")
        predicted = (np.zeros((0, 3)) if pred is None or np.size(pred) == 0 else
                     np.asarray(pred, dtype=np.float64).reshape(len(pred), -1)[:, :3])
        cs, co = self._clearance(grid, predicted, obstacles)
        if self.t0 is None:
            self.t0 = t
        v, w = (float(cmd.v), float(cmd.w)) if math.isfinite(cmd.v) and math.isfinite(cmd.w) else (0.0, 0.0)
        rec = self.cmd if recorded else (math.nan, math.nan)
        self.rows.append((t - self.t0, now, pose[0], pose[1], pose[2], rec[0], rec[1], v, w, solve,
                          math.nan if recorded_solve is None else recorded_solve, cs, co,
                          float(info.get("ok", True) is False), float(len(obstacles))))
        self.statuses.append(str(info.get("status", "")))
        if len(predicted) and t - self.last_plan_t >= 1.0 and len(self.plans) < self.cfg.max_plans:
            self.plans.append((t - self.t0, predicted.copy()))
            self.last_plan_t = t
        return v, w, predicted, now

    def _global_plan(self, now, pose) -> bool:
        """Plan for the goal when the bag holds no global plan (once per replan_period)."""
        from npfield_ros1.navigation import set_plan_with_yaw

        st = self.state
        if st.goal is None or now - self.last_plan_try < self.cfg.replan_period:
            return False
        self.last_plan_try = now
        try:
            res = self.global_planner.make_plan(st.global_grid()[0], pose, st.goal)
        except Exception:  # a planner bug is a failed plan, as in the navigator
            return False
        if not res.success:
            return False
        set_plan_with_yaw(self.planner, res.path, st.goal[2])
        self.has_plan, self.need_plan = True, False
        return True

    def _clearance(self, grid, predicted, obstacles):
        """(static, obstacles) smallest distance [m] of the footprint along the predicted
        poses to the cells' squares and to the obstacles predicted at the stages' times."""
        from npfield_ros1.geometry import transform_points
        from npfield_ros1.potential import StaticContact

        if not len(predicted):
            return math.nan, math.nan
        if self._contact_key is not grid:
            self._contact_key, self._contact = grid, StaticContact(grid, reach=1.0)
        fps = np.stack([transform_points(self.footprint, p) for p in predicted])
        static = float(self._contact.distances(fps).min())
        obst = float(obstacles.footprint_distances(fps, self.dt * np.arange(1, len(predicted) + 1)).min()) \
            if len(obstacles) else math.inf
        return static, obst

    def result(self, wall_s, spans, notes) -> ReplayResult:
        self.bar.close()
        rows = np.array(self.rows, dtype=np.float64).reshape(-1, len(COLUMNS))
        return ReplayResult(self.path, self.cfg, rows, self.statuses, self.plans, self.instants, self.skipped, spans,
                            notes, wall_s, self.state.last_grid, None, self.state.rejected)


def _progress(total: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, unit="instant", desc="replay", disable=not enabled, file=sys.stderr, dynamic_ncols=True)


def replay(bag, cfg: Optional[ReplayConfig] = None, out_bag=None, report_dir=None, progress: bool = False):
    """Replay bag ``bag`` (see the module docstring); ``out_bag``: a copy of the bag with
    ``replay/local_plan`` and ``replay/cmd_vel`` added; ``report_dir``: the report
    (:mod:`.replay_report`). Returns a :class:`ReplayResult`; raises BagError for a bag
    that cannot be replayed (missing topics, unreadable file)."""
    from npfield_ros1.bag.output import OutputBag
    from npfield_ros1.bag.run import typestore

    cfg = cfg or ReplayConfig()
    store = typestore()
    wall = time.perf_counter()
    with BagStream(bag) as stream:
        topics = stream.topics()
        ns = find_namespace(topics, cfg.ns)
        roles = resolve(stream.connections, ns)
        notes = check(roles, ns, cfg.obstacles, bag, topics)
        if not stream.indexed:
            notes.append("%s: its records were read in order" % stream.why_scanned)
        role = "stats" if "stats" in roles else "cmd_vel"
        total = sum(stream.counts.get(c.id, 0) for c in roles[role])
        rep = Replayer(cfg, store, roles, bag, total, progress)
        out = OutputBag(out_bag, bag, stream.connections, store, ns) if out_bag else None
        try:
            for conn, t_ns, raw in stream.messages(stream.connections if out is not None else rep.connections):
                if out is not None:
                    out.copy(conn, t_ns, raw)
                rep.feed(conn, t_ns, raw, out)
            written = out.close() if out is not None else None
        except BaseException:
            if out is not None:
                out.abort()
            rep.bar.close()
            raise
        result = rep.result(time.perf_counter() - wall, list(stream.skipped), notes)
        result.t_start = 1e-9 * stream.start if stream.start is not None else 0.0
    result.out_bag = str(written) if written is not None else None
    if report_dir is not None:
        from npfield_ros1.bag.replay_report import write_replay_report

        write_replay_report(result, Path(report_dir))
    return result
