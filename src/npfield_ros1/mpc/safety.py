"""The check every command passes before the base executes it: the exact footprint along
the rolled-out plan against the map's cells (their squares, as the simulator's contact
rule) and against every tracked obstacle's predicted box at the same times.

Standing still is judged by the same prediction as moving: a braking plan whose stopped
footprint a walker's predicted box reaches is unsafe too, so the fallbacks can choose to
evade instead.
"""

import math
from dataclasses import dataclass, replace

import numpy as np

from npfield_ros1.geometry import ObstacleSet, transform_points
from npfield_ros1.geometry.path import wrap_angle
from npfield_ros1.maps import GridMap, crop_cells
from npfield_ros1.potential import FootprintChecker
from npfield_ros1.potential.reference import occupancy_mask, sdf_cells


@dataclass
class SafetyVerdict:
    safe: bool
    first_bad: object  # index into the checked states of the first unsafe stage, or None
    wall_clear: bool  # the map part alone passed
    min_obstacle_distance: float  # m over the stages (+inf without obstacles)
    first_obstacle: float  # s until a walker's predicted box first comes within the margin (inf: never)
    clearance: float = math.inf  # m to the walkers' predicted boxes as tracked (not grown, no margin); 0: contact
    first_wall: object = None  # index into the checked states of the first that the map part fails, or None


class SafetyCheck:
    """``check(X, obstacles)`` for states X (N+1, 4) at t = 0, dt, .., N dt; ``prepare``
    once per cycle with the map around the robot."""

    def __init__(self, footprint, dt: float, substeps: int, wall_margin: float, obstacle_margin: float,
                 reach: float, speed_margin: float = 0.0, unseen_growth: float = 0.0):
        self.footprint = np.asarray(footprint, dtype=np.float64)
        self.checker = FootprintChecker(self.footprint)
        self.dt, self.substeps = float(dt), max(1, int(substeps))
        self.wall_margin, self.obstacle_margin = float(wall_margin), float(obstacle_margin)
        self.reach = float(reach)  # m from the robot that a plan can sweep
        self.speed_margin = float(speed_margin)  # s: a walker's box grows by its speed x this on each side
        # m/s: a track coasting unseen may be anywhere this much farther from its prediction
        # per second since its last measurement (the seconds of the plan included)
        self.unseen_growth = float(unseen_growth)
        self.grid = None

    def prepare(self, grid: GridMap, centre) -> None:
        """Crop the map around ``centre`` (outside = occupied) for this cycle's checks."""
        res = grid.resolution
        half = self.reach + self.checker.radius + 2 * res
        n = int(math.ceil(2 * half / res))
        c0 = int(math.floor((centre[0] - half - grid.origin[0]) / res))
        r0 = int(math.floor((centre[1] - half - grid.origin[1]) / res))
        self.grid = crop_cells(grid, r0, c0, n, n)
        # Distance [m] from each crop cell's centre to the nearest occupied cell's centre,
        # the crop's outside counting as occupied: a pose whose cell lies farther than the
        # footprint's radius, the margin and two half-diagonals (the pose within its cell,
        # the square around its centre) is clear without the exact test, which costs most
        # of a check and is needed only next to walls.
        # (sdf_cells: centre distance less half a cell for free cells, <= 0 for occupied.)
        sdf = sdf_cells(occupancy_mask(self.grid.data, True), edge_occupied=True).astype(np.float64)
        self._wall_far = (sdf + 0.5) * res - math.sqrt(2.0) * res - 1e-6

    def _clear(self, poses, margin):
        """(P,) bool: the footprint at map poses (P, 3) clear of the crop by > margin, the
        exact test (:class:`FootprintChecker`) only for poses near a wall."""
        g = self.grid
        res = g.resolution
        r = np.floor((poses[:, 1] - g.origin[1]) / res).astype(np.int64)
        c = np.floor((poses[:, 0] - g.origin[0]) / res).astype(np.int64)
        h, w = self._wall_far.shape
        inside = (r >= 0) & (r < h) & (c >= 0) & (c < w)
        far = np.zeros(len(poses), bool)
        far[inside] = self._wall_far[r[inside], c[inside]] > self.checker.radius + margin
        ok = np.ones(len(poses), bool)
        near = ~far
        if near.any():
            ok[near] = self.checker.clear(g, poses[near], margin)
        return ok

    def _dense(self, X):
        """Poses (M, N, S, 3) between stages, ending at each stage, for M plans (M, N+1, 4):
        a 1 m body turning near a corner can touch it between two 0.5 s samples."""
        s = self.substeps
        t = np.linspace(0.0, 1.0, s, endpoint=False)[1:]
        a, b = X[:, :-1, None, :3], X[:, 1:, None, :3]
        d = b - a
        d[..., 2] = wrap_angle(d[..., 2])
        between = a + t[None, None, :, None] * d
        return np.concatenate([between, b], axis=2)

    def check(self, X, obstacles: ObstacleSet, wall_margin=None) -> SafetyVerdict:
        """``wall_margin``: instead of the configured one (a creep through a tight passage)."""
        return self.check_many([X], obstacles, wall_margin)[0]

    def check_many(self, plans, obstacles: ObstacleSet, wall_margin=None) -> list:
        """One :class:`SafetyVerdict` per plan of ``plans`` (each (N+1, 4), one N): all
        their footprints go through one vectorised pass, a fraction of the time of
        checking them one by one (the fallbacks check some twenty candidates)."""
        if len(plans) == 0:
            return []
        X = np.asarray(plans, dtype=np.float64)  # (M, N+1, 4)
        m, n = X.shape[0], X.shape[1] - 1
        dense = self._dense(X)  # (M, N, S, 3)
        margin = self.wall_margin if wall_margin is None else float(wall_margin)
        wall_ok = self._clear(dense.reshape(-1, 3), margin).reshape(m, n, -1).all(axis=2)  # (M, N)
        first_obs = np.full(m, math.inf)
        clearance = np.full(m, math.inf)
        if len(obstacles):
            # Obstacles against the sub-steps too: a 1.2 m/s walker crosses 0.6 m in a stage.
            sub = np.linspace(0.0, 1.0, self.substeps + 1)[1:]
            t_plan = ((np.arange(n)[:, None] + sub[None, :]) * self.dt).ravel()  # (N * S,)
            t_dense = np.tile(t_plan, m)
            rob = transform_points(self.footprint, dense.reshape(-1, 3))  # (M * N * S, K, 2)
            # The prediction as tracked grades plans that all fail the margins: the one
            # that keeps farthest from where the walker is heading is chosen.
            # Only the footprint-box pairs that can be a plan's nearest or within the margin
            # get the exact polygon distance, the rest cannot change a verdict: centre
            # distance less both radii bounds a pair from below, plus the robot's radius
            # from above (a box's centre lies in it).
            rows = np.repeat(np.arange(m), n * self.substeps)  # (M * N * S,) plan of each pose
            centres = obstacles.predicted_poses(t_dense)[..., :2]  # (O, M * N * S, 2)
            cd = np.hypot(*np.moveaxis(centres - dense.reshape(-1, 3)[None, :, :2], 2, 0))  # (O, M * N * S)
            r_robot = self.checker.radius
            # A coasting track's reach (O, M * N * S): where the walker may be by then, its
            # box grown by unseen_growth per second unseen (a walker that turned where the
            # laser could not see it); 0 for tracks measured now, and for standing ones (the
            # planner's obstacles stand below still_speed): a person seen standing is
            # judged to stay, seen or not.
            grow = np.array([self.unseen_growth * o.unseen if o.unseen > 0 and o.speed > 0 else 0.0
                             for o in obstacles.obstacles])
            reach = (grow[:, None] > 0) * (grow[:, None] + self.unseen_growth * t_dense[None, :])
            nearest = np.full(m, np.inf)
            np.minimum.at(nearest, rows, (cd + r_robot - reach).min(axis=0))  # (M,) a bound on each plan's nearest
            bound = np.maximum(nearest, self.obstacle_margin)[rows] + 1e-9

            def pairs(boxes):  # (O, M * N * S) bool
                half = np.array([0.5 * math.hypot(o.length, o.width) for o in boxes.obstacles])
                return cd - r_robot - half[:, None] - reach <= bound[None, :]

            def distances(boxes):  # (M, N * S): to the nearest box, less each one's reach
                each = boxes.footprint_distances_each(rob, t_dense, pairs(boxes))  # (O, M * N * S)
                return np.maximum(each - reach, 0.0).min(axis=0).reshape(m, -1)

            d_dense = obstacles.footprint_distances(rob, t_dense, pairs(obstacles)).reshape(m, -1)  # (M, N * S)
            clearance = d_dense.min(axis=1)
            if self.speed_margin > 0:
                # A fast walker can turn or speed up before the next cycle sees it: its box
                # grows with its speed (0.3 m/s: +8 cm a side; 1.2 m/s: +30 cm).
                grown = ObstacleSet([replace(o, length=o.length + 2 * self.speed_margin * o.speed,
                                             width=o.width + 2 * self.speed_margin * o.speed)
                                     for o in obstacles.obstacles])
                d_dense = distances(grown)
            elif reach.any():
                d_dense = distances(obstacles)
            hit = d_dense <= self.obstacle_margin
            first_obs = np.where(hit.any(axis=1), t_plan[np.argmax(hit, axis=1)], math.inf)
            d = d_dense.reshape(m, n, -1).min(axis=2)  # (M, N)
        else:
            d = np.full((m, n), np.inf)
        bad = ~wall_ok | (d <= self.obstacle_margin)  # (M, N)
        out = []
        for i in range(m):
            first = int(np.argmax(bad[i])) + 1 if bad[i].any() else None
            first_wall = None if wall_ok[i].all() else int(np.argmax(~wall_ok[i])) + 1
            out.append(SafetyVerdict(not bad[i].any(), first, bool(wall_ok[i].all()),
                                     float(d[i].min()) if n else math.inf, float(first_obs[i]),
                                     float(clearance[i]), first_wall))
        return out
