"""One navigation run from a ROS 1 bag (as ``husky_npfield.launch record:=true`` or
``make demo`` record it) into numpy arrays, with rosbags (pure Python: no ROS install,
no master), so that runs recorded on a robot can be plotted and measured offline.

Topics are matched by name suffix, so a bag recorded under a robot namespace reads the
same. Every topic is optional: what is missing is empty.
"""

import math
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Dict, List, Optional

import numpy as np

from npfield_ros1.bag.errors import BagError
from npfield_ros1.resources import share_dir


@lru_cache(maxsize=1)
def typestore():
    """ROS 1 Noetic's types plus this package's messages (from the package's ``msg/``)."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    types = {}
    for f in sorted((share_dir() / "msg").glob("*.msg")):
        types.update(get_types_from_msg(f.read_text(), "npfield_ros1/msg/%s" % f.stem))
    store.register(types)
    return store


def _yaw(q) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _stamp(h) -> float:
    return h.stamp.sec + 1e-9 * h.stamp.nanosec


@dataclass
class GridRecord:
    data: np.ndarray  # (H, W) int8, row 0 at the origin's y
    resolution: float
    origin: tuple  # (x, y) of cell (0, 0)'s corner
    stamp: float


@dataclass
class RunRecord:
    pose: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))  # (T, 4) t, x, y, yaw (ground truth, else odometry)
    walkers: List[tuple] = field(default_factory=list)  # (t, (M, 4) x, y, vx, vy)
    stats: np.ndarray = field(default_factory=lambda: np.zeros((0, 5)))  # (S, 5) t, latency, solve, cycle, fallback
    states: List[tuple] = field(default_factory=list)  # (t, state, planner_status)
    local_plans: List[tuple] = field(default_factory=list)  # (t, (K, 3) x, y, yaw)
    clearance: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # (C, 2) t, min clearance [m]
    collision: bool = False  # the simulator's ground truth said so at least once
    grid: Optional[GridRecord] = None  # the newest static map
    potential: Optional[GridRecord] = None  # the newest predicted potential (0..100)
    results: List[tuple] = field(default_factory=list)  # (t, status, text) of move_base/result
    topics: Dict[str, int] = field(default_factory=dict)  # message count per topic read
    skipped: List[str] = field(default_factory=list)  # the parts of a damaged bag that could not be read


def _grid(m) -> GridRecord:
    info = m.info
    data = np.asarray(m.data, dtype=np.int8).reshape(info.height, info.width)
    return GridRecord(data, float(info.resolution), (info.origin.position.x, info.origin.position.y), _stamp(m.header))


# (name suffix, message type, handler)
def _handlers(rec: RunRecord, rows: Dict[str, list]):
    """Handlers filling ``rec``; the array fields collect into ``rows`` (one array each at
    the end, not a copy per message)."""
    def pose(m):
        rows["gt_pose"].append((_stamp(m.header), m.pose.position.x, m.pose.position.y, _yaw(m.pose.orientation)))

    def odom(m):
        p = m.pose.pose
        rows["odom_pose"].append((_stamp(m.header), p.position.x, p.position.y, _yaw(p.orientation)))

    def walkers(m):
        states = []
        for o in m.obstacles:
            pts = np.array([[p.x, p.y] for p in o.polygon.points]) if o.polygon.points else np.zeros((1, 2))
            c = pts.mean(axis=0)
            states.append((c[0], c[1], o.velocities.twist.linear.x, o.velocities.twist.linear.y))
        rec.walkers.append((_stamp(m.header), np.array(states).reshape(-1, 4)))

    def stats(m):
        rows["stats"].append((_stamp(m.header), m.latency, m.solve_time, m.cycle_time, float(m.fallback)))
        if not rec.states or rec.states[-1][1:] != (m.state, m.planner_status.split(":")[0]):
            rec.states.append((_stamp(m.header), m.state, m.planner_status.split(":")[0]))

    def plan(m):
        xy = np.array([[p.pose.position.x, p.pose.position.y, _yaw(p.pose.orientation)] for p in m.poses]).reshape(-1, 3)
        rec.local_plans.append((_stamp(m.header), xy))

    def clearance(m, t):
        rows["clearance"].append((t, m.data))

    def collision(m):
        rec.collision = rec.collision or bool(m.data)

    def grid(m):
        rec.grid = _grid(m)

    def potential(m):
        rec.potential = _grid(m)

    def result(m, t):
        rec.results.append((t, int(m.status.status), m.status.text))

    return [("ground_truth/pose", pose, False), ("odometry/filtered", odom, False), ("ground_truth/walkers", walkers, False),
            ("move_base/stats", stats, False), ("local_plan", plan, False), ("ground_truth/min_clearance", clearance, True),
            ("ground_truth/collision", collision, False), ("map", grid, False), ("rtabmap/grid_map", grid, False),
            ("move_base/potential", potential, False), ("move_base/result", result, True)]


def read_run(path) -> RunRecord:
    """The run in bag ``path``; raises BagError for a file that is not a readable bag. A
    bag without a usable index or with damaged chunks reads as far as it can
    (:mod:`.stream`); ``skipped`` says what was lost."""
    from npfield_ros1.bag.stream import BagStream

    path = Path(path)
    rec, rows = RunRecord(), {"gt_pose": [], "odom_pose": [], "stats": [], "clearance": []}
    handlers = _handlers(rec, rows)
    store = typestore()
    try:
        with BagStream(path) as reader:
            chosen = {}
            for c in reader.connections:
                name = c.topic.strip("/")
                if name.startswith("replay/") or "/replay/" in name:
                    continue  # a replay's output (npfield replay --out), not the run's
                for suffix, fn, wants_t in handlers:
                    if name == suffix or name.endswith("/" + suffix):
                        chosen[c.id] = (c, fn, wants_t)
                        break
            for c, _, _ in chosen.values():
                if c.msgtype not in store.types:
                    # A type the Noetic store lacks (move_base_msgs, ...): the bag carries
                    # its full definition.
                    from rosbags.typesys import get_types_from_msg

                    store.register(get_types_from_msg(c.msgdef.data, c.msgtype))
            for conn, t, raw in reader.messages(connections=[c for c, _, _ in chosen.values()]):
                c, fn, wants_t = chosen[conn.id]
                try:
                    msg = store.deserialize_ros1(raw, conn.msgtype)
                except Exception as exc:  # rosbags raises several types for a corrupt record
                    raise BagError("%s: %s: undecodable %s message: %s" % (path, conn.topic, conn.msgtype, exc)) from None
                if wants_t:
                    fn(msg, 1e-9 * t)
                else:
                    fn(msg)
                rec.topics[conn.topic] = rec.topics.get(conn.topic, 0) + 1
            t0 = 1e-9 * reader.start if reader.start is not None else 0.0
            rec.skipped = [sk.describe(t0) for sk in reader.skipped]
    except BagError:
        raise
    except Exception as exc:  # ReaderError and OS errors: the file itself
        raise BagError("%s: not a readable ROS 1 bag: %s" % (path, exc)) from None
    rec.pose = np.array(rows["gt_pose"] or rows["odom_pose"], dtype=np.float64).reshape(-1, 4)
    rec.stats = np.array(rows["stats"], dtype=np.float64).reshape(-1, 5)
    rec.clearance = np.array(rows["clearance"], dtype=np.float64).reshape(-1, 2)
    return rec
