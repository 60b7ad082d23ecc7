"""The planner's inputs rebuilt from recorded messages (rosbags' message objects, which
carry the same field names as ROS's): the tf tree, the costmaps reassembled from full
grids and updates (or the static map), odometry, the tracked obstacles (recorded, or
re-estimated by the tracker from the recorded scans), the goal and the global plan.

Each holder keeps only the newest state (a scan is used and dropped), so memory does
not grow with the length of the bag.
"""

import math
from typing import Dict, List, Optional, Tuple

import numpy as np

from npfield_ros1.bag.errors import BagError
from npfield_ros1.costmap import CostmapError, CostmapTopicPair, planner_grid
from npfield_ros1.geometry import MovingObstacle
from npfield_ros1.maps import GridMap, MapError

PLANNER_RESOLUTION = 0.1  # m: the planners' grid (the models' cell)
LETHAL_MAP_VALUE = 65  # a /map value counted as an obstacle: the static layer's lethal_cost_threshold (costmap_common.yaml)


def yaw_of(q) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def stamp_of(header) -> float:
    return header.stamp.sec + 1e-9 * header.stamp.nanosec


def frame_of(name: str) -> str:
    return name.lstrip("/")


def compose(a, b):
    """Pose b (in a's frame) in a's parent frame."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2])


def invert(a):
    c, s = math.cos(a[2]), math.sin(a[2])
    return (-c * a[0] - s * a[1], s * a[0] - c * a[1], -a[2])


class TfTree:
    """The newest planar transform of every frame to its parent, from /tf and /tf_static."""

    def __init__(self):
        self.edges: Dict[str, Tuple[str, tuple, float]] = {}  # child -> (parent, (x, y, yaw), stamp)

    def add(self, msg) -> None:
        for t in msg.transforms:
            tr, q = t.transform.translation, t.transform.rotation
            pose = (float(tr.x), float(tr.y), yaw_of(q))
            if all(math.isfinite(v) for v in pose):
                self.edges[frame_of(t.child_frame_id)] = (frame_of(t.header.frame_id), pose, stamp_of(t.header))

    def _to_root(self, frame):
        """(root, pose of ``frame`` in root, oldest stamp on the way, chain)."""
        pose, oldest, chain = (0.0, 0.0, 0.0), math.inf, [frame]
        while frame in self.edges and len(chain) < 64:
            parent, p, stamp = self.edges[frame]
            pose = compose(p, pose)
            if stamp > 0:
                oldest = min(oldest, stamp)
            frame = parent
            chain.append(frame)
        return frame, pose, oldest, chain

    def lookup(self, target: str, source: str):
        """(x, y, yaw) of ``source`` in ``target`` and the oldest stamp used (inf: all static
        or identity); None when the two frames are not connected."""
        target, source = frame_of(target), frame_of(source)
        rt, pt, st, _ = self._to_root(target)
        rs, ps, ss, _ = self._to_root(source)
        if rt != rs:
            return None
        return compose(invert(pt), ps), min(st, ss)


def grid_of(msg, topic: str) -> GridMap:
    """An OccupancyGrid message as a GridMap; BagError naming ``topic`` when malformed."""
    info = msg.info
    w, h = int(info.width), int(info.height)
    data = np.asarray(msg.data, dtype=np.int8)
    if w <= 0 or h <= 0 or data.size != w * h:
        raise BagError("%s: a %d x %d grid with %d values" % (topic, w, h, data.size))
    if abs(yaw_of(info.origin.orientation)) > 1e-6:
        raise BagError("%s: rotated grid origins are not supported" % topic)
    try:
        return GridMap(data.reshape(h, w).copy(), float(info.resolution),
                       (float(info.origin.position.x), float(info.origin.position.y)), frame_of(msg.header.frame_id) or "map")
    except MapError as exc:
        raise BagError("%s: %s" % (topic, exc)) from None


class CostmapInput:
    """A costmap_2d topic pair (``costmap`` + ``costmap_updates``) reassembled; the planner
    grid rebuilt only after a change."""

    def __init__(self, topic: str):
        self.topic, self.pair = topic, CostmapTopicPair()
        self.version, self._grid, self._grid_version = 0, None, -1
        self.rejected = 0

    def full(self, msg) -> None:
        try:
            g = grid_of(msg, self.topic)
            self.pair.on_costmap(g.data, g.resolution, g.origin, g.name)
            self.version += 1
        except (BagError, CostmapError):
            self.rejected += 1  # as the node: a malformed costmap is refused, the last good one stays

    def update(self, msg) -> None:
        try:
            self.pair.on_update(int(msg.x), int(msg.y), int(msg.width), int(msg.height),
                                np.asarray(msg.data, dtype=np.int8), frame_of(msg.header.frame_id))
            self.version += 1
        except CostmapError:
            self.rejected += 1

    @property
    def ready(self) -> bool:
        return self.pair.ready

    @property
    def frame(self) -> str:
        return self.pair.frame or "map"

    def grid(self) -> Optional[GridMap]:
        if not self.pair.ready:
            return None
        if self._grid_version != self.version:
            self._grid, self._grid_version = self.pair.planner_grid(PLANNER_RESOLUTION, True), self.version
        return self._grid


class MapInput(CostmapInput):
    """The static map (``map`` + ``map_updates``) as the global grid when no costmap was
    recorded: cells at or above the static layer's lethal threshold are obstacles."""

    def grid(self) -> Optional[GridMap]:
        if not self.pair.ready:
            return None
        if self._grid_version != self.version:
            v = self.pair.values
            lethal = np.where(v >= LETHAL_MAP_VALUE, 100, np.where(v < 0, -1, 0))
            self._grid = planner_grid(lethal, self.pair.resolution, self.pair.origin, PLANNER_RESOLUTION, True)
            self._grid_version = self.version
        return self._grid

    def static_map(self) -> Optional[GridMap]:
        """The map as recorded (for the tracker's static filter)."""
        if not self.pair.ready:
            return None
        return GridMap(self.pair.values.copy(), self.pair.resolution, tuple(self.pair.origin), self.frame)


def obstacles_of(msg, topic: str) -> List[MovingObstacle]:
    """A DynamicObstacleArray's boxes (centre = mean of the outline, as the node reads
    them); malformed entries are dropped."""
    out = []
    for o in msg.obstacles:
        pts = o.polygon.points
        if not pts:
            continue
        cx, cy = float(np.mean([p.x for p in pts])), float(np.mean([p.y for p in pts]))
        vx, vy = float(o.velocities.twist.linear.x), float(o.velocities.twist.linear.y)
        vals = (cx, cy, vx, vy, float(o.length), float(o.width))
        if all(math.isfinite(v) for v in vals) and o.length > 0 and o.width > 0:
            out.append(MovingObstacle(cx, cy, yaw_of(o.orientation), vx, vy, float(o.length), float(o.width), int(o.id),
                                      unseen_of(msg.header, o.header)))
    return out


def unseen_of(array_header, header) -> float:
    """s an obstacle of an array has gone unmeasured: the tracker stamps a coasting track
    with its last measurement (0 for an unstamped one or one measured at the array's time)."""
    if header is None or (header.stamp.sec == 0 and header.stamp.nanosec == 0):
        return 0.0
    return max(0.0, stamp_of(array_header) - stamp_of(header))


def in_frame(obstacles: List[MovingObstacle], pose) -> List[MovingObstacle]:
    """Obstacles given in a frame whose pose in the global frame is ``pose``."""
    return [o.transformed(pose) for o in obstacles]


def scan_points(msg, sensor_pose) -> np.ndarray:
    """(N, 2) global-frame points of a LaserScan's valid beams, the laser at ``sensor_pose``."""
    n = len(msg.ranges)
    if n == 0 or not math.isfinite(msg.angle_increment) or msg.angle_increment == 0:
        return np.zeros((0, 2))
    r = np.asarray(msg.ranges, dtype=np.float64)
    a = msg.angle_min + msg.angle_increment * np.arange(n) + sensor_pose[2]
    ok = np.isfinite(r) & (r >= msg.range_min) & (r <= msg.range_max)
    return np.column_stack([sensor_pose[0] + r[ok] * np.cos(a[ok]), sensor_pose[1] + r[ok] * np.sin(a[ok])])


class TrackedObstacles:
    """The package's tracker run on the recorded scans (its node's rules: the map as the
    static filter, a scan older than the last one dropped, a clock jump resets)."""

    def __init__(self, tracker_cfg, global_frame: str):
        from npfield_ros1.tracking import ObstacleTracker

        self.tracker, self.frame = ObstacleTracker(tracker_cfg), global_frame
        self.latest = None  # (stamp, [MovingObstacle])
        self.scans = self.dropped = 0

    def set_map(self, grid: Optional[GridMap]) -> None:
        if grid is not None:
            self.tracker.set_static_map(grid)

    def scan(self, msg, tf: TfTree) -> None:
        from npfield_ros1.tracking import ScanView, TrackingError

        found = tf.lookup(self.frame, msg.header.frame_id)
        stamp = stamp_of(msg.header)
        if found is None or not self.tracker.has_map:
            self.dropped += 1
            return
        last = self.tracker.t
        if last is not None and stamp < last - 1e-6:
            if last - stamp < 2.0:
                self.dropped += 1
                return
            self.tracker.reset()
        pose = found[0]
        try:
            view = None
            if len(msg.ranges) and math.isfinite(msg.angle_increment) and msg.angle_increment != 0:
                view = ScanView.from_scan(pose[2], msg.angle_min, msg.angle_increment, msg.ranges, msg.range_max)
            tracks = self.tracker.update(scan_points(msg, pose), pose[:2], stamp, view)
        except TrackingError:
            self.dropped += 1
            return
        self.scans += 1
        self.latest = (stamp, [MovingObstacle(t.x, t.y, t.heading, t.vx, t.vy, t.length, t.width, t.id, t.unseen)
                               for t in tracks])
