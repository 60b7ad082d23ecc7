"""``dynamic_obstacles``: the tracked walkers (``obstacles``, DynamicObstacleArray).

The cells a tracked walker covers (its box grown by ``margin`` for the tracker's error)
belong to this layer: the obstacle layer neither marks laser points there nor keeps its
old marks there, so a walker leaves no trail. Each walker's current box, predicted to
the update time at its tracked velocity, is written as lethal: what the neural models
were trained to see at k = 0.
"""

import math
from dataclasses import dataclass
from typing import List

import numpy as np

from npfield_ros1.config import ConfigError
from npfield_ros1.costmap.costs import LETHAL_OBSTACLE
from npfield_ros1.costmap.layers.base import Layer, grow
from npfield_ros1.geometry import MovingObstacle, points_in_polygon, rectangle_polygon, transform_points
from npfield_ros1.geometry.polygon import polygon_cells


@dataclass
class DynamicObstacleLayerConfig:
    enabled: bool = True
    topic: str = "obstacles"  # npfield_ros1/DynamicObstacleArray from the tracker
    margin: float = 0.15  # m around a box that the layer owns: the tracker's position error (p95 0.05-0.22 m)
    max_age: float = 0.5  # s: older tracks are dropped (the tracker publishes at the laser's 10 Hz)
    predict: bool = True  # move boxes to the update time at their tracked velocity
    # s: a track whose own stamp (its last measurement) is older than the array's by more
    # is not marked: the tracker's max_coast, beyond which it keeps a track only because the
    # laser cannot see it; such a prediction is the local planner's input, and a costmap
    # marks what was measured
    max_unseen: float = 1.5

    def __post_init__(self):
        if not (self.margin >= 0 and self.max_age > 0 and self.max_unseen >= 0):
            raise ConfigError("dynamic_obstacles: margin >= 0, max_age > 0 and max_unseen >= 0 required")


class DynamicObstacleLayer(Layer):
    def __init__(self, name, cfg: DynamicObstacleLayerConfig, costmap):
        super().__init__(name, cfg, costmap)
        self.obstacles: List[MovingObstacle] = []
        self.stamp = -math.inf
        self.now = -math.inf
        self._boxes = []  # (K, 4, 2) current boxes, global frame

    def set_obstacles(self, obstacles: List[MovingObstacle], stamp: float) -> None:
        self.obstacles, self.stamp = list(obstacles), float(stamp)

    def set_time(self, now: float) -> None:
        self.now = float(now)

    def _current(self, grown: float):
        if self.now - self.stamp > self.cfg.max_age:
            return []
        dt = max(0.0, self.now - self.stamp) if self.cfg.predict and math.isfinite(self.now) else 0.0
        return [transform_points(rectangle_polygon(o.length + 2 * grown, o.width + 2 * grown), o.pose_at(dt))
                for o in self.obstacles]

    def owns(self, points: np.ndarray) -> np.ndarray:
        """(N,) bool: points inside a tracked box grown by the margin."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        out = np.zeros(len(p), bool)
        for box in self._current(self.cfg.margin):
            out |= points_in_polygon(p, box)
        return out

    def update_bounds(self, robot_pose, bounds):
        old = self._boxes
        self._boxes = self._current(0.0)
        for b in list(old) + list(self._boxes):
            grow(bounds, *(b.min(0) - self.cfg.margin), *(b.max(0) + self.cfg.margin))

    def update_costs(self, master, bounds):
        for box in self._boxes:
            # Cells whose centre lies in the box (the dataset's rasterisation of a walker).
            master.costs[polygon_cells(box, master.origin, master.resolution, master.shape)] = LETHAL_OBSTACLE

    def reset(self):
        self.obstacles, self._boxes = [], []

    def stale(self, now):
        return []  # no tracks is a valid state (nobody in view)
