"""One closed-loop episode: global plan (Theta*), then the local planner at a fixed control
period driving a diff-drive Husky that follows cmd_vel within the hardware limits."""

import math
import time
from dataclasses import dataclass, field
from typing import List

import numpy as np

from npfield_ros1.geometry import MovingObstacle, ObstacleSet, transform_points, validate_polygon
from npfield_ros1.geometry.kinematics import HUSKY_MAX_A, HUSKY_MAX_W, rk4_step
from npfield_ros1.maps import GridMap
from npfield_ros1.planners import RobotState, World, create_planner
from npfield_ros1.potential import min_sdf_under_footprint, occupancy_mask, sdf_cells


@dataclass
class EpisodeResult:
    success: bool  # goal reached without collision
    collided: bool
    time: float  # s simulated
    min_clearance_obstacles: float  # m, footprint to the nearest walker over the run
    min_sdf_cells: float  # min SDF under the footprint over the run (< 0: touched an occupied cell)
    path_length: float  # m driven
    trajectory: np.ndarray  # (T, 5) t, x, y, theta, v
    latencies: List[float] = field(default_factory=list)  # s per planner call
    message: str = ""


def run_episode(local_planner, grid: GridMap, start, goal, obstacles: List[MovingObstacle], footprint,
                dt: float = 0.1, max_time: float = 60.0, global_path=None, stop_on_collision: bool = True) -> EpisodeResult:
    """Drive from ``start`` (x, y, theta) to ``goal`` (x, y); obstacles move at constant velocity."""
    poly = validate_polygon(footprint)
    if global_path is None:
        plan = create_planner("npfield_ros1/ThetaStar", {"robot_width": float(np.ptp(poly[:, 1]))}).make_plan(grid, start, goal)
        if not plan.success:
            return EpisodeResult(False, False, 0.0, math.inf, math.inf, 0.0, np.zeros((0, 5)), message=plan.message)
        global_path = plan.path
    local_planner.set_plan(global_path)
    sdf = sdf_cells(occupancy_mask(grid.data))
    s = np.array([start[0], start[1], start[2], 0.0])
    w_prev = 0.0
    traj, lat = [], []
    min_obs, min_sdf, dist = math.inf, math.inf, 0.0
    collided = False
    steps = int(round(max_time / dt))
    for k in range(steps + 1):
        t = k * dt
        now = ObstacleSet([MovingObstacle(o.x + o.vx * t, o.y + o.vy * t, o.theta, o.vx, o.vy, o.length, o.width, o.id)
                           for o in obstacles])
        traj.append([t, *s])
        local_pose = (s[0] - grid.origin[0], s[1] - grid.origin[1], s[2])
        m = float(min_sdf_under_footprint(sdf, grid.resolution, poly, [local_pose])[0])
        min_sdf = min(min_sdf, m)
        min_obs = min(min_obs, float(now.footprint_distances(transform_points(poly, s[:3])[None], [0.0])[0]))
        if m < 0 or min_obs <= 0.0:
            collided = True
            if stop_on_collision:
                break
        state = RobotState(s[0], s[1], s[2], s[3], w_prev)
        if local_planner.is_goal_reached(state):
            return EpisodeResult(not collided, collided, t, min_obs, min_sdf, dist, np.array(traj), lat, "goal reached")
        t0 = time.perf_counter()
        cmd, info = local_planner.compute_velocity_commands(state, World(grid, now, t))
        lat.append(time.perf_counter() - t0)
        # The base follows cmd_vel within the Husky controller's acceleration limits.
        a = float(np.clip((cmd.v - s[3]) / dt, -HUSKY_MAX_A, HUSKY_MAX_A))
        w = float(np.clip(cmd.w, -HUSKY_MAX_W, HUSKY_MAX_W))
        s_next = rk4_step(s, [a, w], dt)
        dist += math.hypot(s_next[0] - s[0], s_next[1] - s[1])
        s, w_prev = s_next, w
    return EpisodeResult(False, collided, len(traj) * dt, min_obs, min_sdf, dist, np.array(traj), lat,
                         "collision" if collided else "timeout")
