"""What a closed-loop planner is told about the walkers.

``TruthPerception``: the true states. ``TrackerPerception``: the package's tracker on the
simulated front laser, as on the robot: scans at the laser's rate on their own clock
(not the planner's), the scene map as the tracker's static map, and the confirmed tracks
extrapolated at constant velocity from the last scan to the planner's call.
"""

import math

import numpy as np

from npfield_ros1.geometry import MovingObstacle, ObstacleSet
from npfield_ros1.maps import GridMap
from npfield_ros1.potential import occupancy_mask
from npfield_ros1.sim.laser import LaserConfig, scan
from npfield_ros1.tracking import ObstacleTracker, ScanView, TrackerConfig


class TruthPerception:
    def __init__(self, walkers):
        self.walkers = walkers

    def tick(self, t: float, pose) -> None:
        pass

    def observe(self, t: float, pose) -> ObstacleSet:
        return ObstacleSet([w.obstacle(t) for w in self.walkers])


class TrackerPerception:
    def __init__(self, grid: GridMap, walkers, rng: np.random.Generator, laser: LaserConfig = LaserConfig(),
                 tracker: TrackerConfig = TrackerConfig()):
        self.grid, self.walkers, self.rng, self.laser = grid, walkers, rng, laser
        self.occupied = occupancy_mask(grid.data)
        self.tracker = ObstacleTracker(tracker)
        self.tracker.set_static_map(grid)
        self.next_scan = 0.0
        self.tracks, self.t_scan = [], 0.0
        self.scans = 0

    def tick(self, t: float, pose) -> None:
        if t + 1e-9 < self.next_scan:
            return
        self.next_scan += 1.0 / self.laser.rate
        walkers = [w.obstacle(t) for w in self.walkers]
        ranges = scan(self.laser, self.occupied, self.grid.resolution, self.grid.origin, pose, walkers, 0.0, self.rng)
        x, y, th = pose
        mx, my, myaw = self.laser.mount
        sx, sy = x + math.cos(th) * mx - math.sin(th) * my, y + math.sin(th) * mx + math.cos(th) * my
        ok = np.isfinite(ranges)
        a = self.laser.angles[ok] + th + myaw
        pts = np.column_stack([sx + ranges[ok] * np.cos(a), sy + ranges[ok] * np.sin(a)])
        view = ScanView.from_scan(th + myaw, float(self.laser.angles[0]), float(self.laser.angles[1] - self.laser.angles[0]),
                                  ranges, self.laser.range_max)
        self.tracks = self.tracker.update(pts, (sx, sy), t, view)
        self.t_scan = t
        self.scans += 1

    def observe(self, t: float, pose) -> ObstacleSet:
        self.tick(t, pose)
        age = t - self.t_scan
        return ObstacleSet([MovingObstacle(tr.x, tr.y, tr.heading, tr.vx, tr.vy, tr.length, tr.width, tr.id,
                                           tr.unseen).moved_on(age) for tr in self.tracks])
