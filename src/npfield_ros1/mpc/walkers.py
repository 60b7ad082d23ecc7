"""How the MPC treats the tracked walkers: which count, how they are predicted for the
SQP's walker term, how fast to drive beside them, and when a detour around one is over."""

import math
from dataclasses import replace

import numpy as np

from npfield_ros1.geometry import ObstacleSet
from npfield_ros1.mpc.config import MPCConfig


def obstacle_ahead(cfg: MPCConfig, x0, obstacles: ObstacleSet) -> bool:
    """Whether a walker is still within detour_release ahead of the robot (the detour holds)."""
    h = np.array([math.cos(x0[2]), math.sin(x0[2])])
    for o in obstacles.obstacles:
        d = np.array([o.x, o.y]) - x0[:2]
        if np.hypot(*d) < cfg.detour_release and d @ h > -0.5:
            return True
    return False


def walker_discs(cfg: MPCConfig, x0, obstacles: ObstacleSet):
    """Predicted centres (M, N, 2) at the stage times and disc radii (M,) of the walkers
    within walker_range, for the SQP's walker term (radius grows with speed as the
    safety check's boxes do)."""
    c = cfg
    near = [o for o in obstacles.obstacles if math.hypot(o.x - x0[0], o.y - x0[1]) <= c.walker_range]
    if not near or c.w_walker <= 0:
        return None
    times = c.dt * np.arange(1, c.horizon + 1)
    Q = ObstacleSet(near).predicted_poses(times)[..., :2]
    R = np.array([c.walker_clearance + c.walker_speed_margin * o.speed for o in near])
    return Q, R


def as_planned(cfg: MPCConfig, obstacles: ObstacleSet) -> ObstacleSet:
    """The obstacles as the plan treats them: a track slower than still_speed stands.
    A standing person's tracked velocity is noise of a few cm/s; extrapolated over the
    5 s horizon it sweeps half a metre in a random direction and blocks a passage
    beside them (the tracker's estimate settles above this once they walk)."""
    still = cfg.still_speed
    if not any(0.0 < o.speed < still for o in obstacles.obstacles):
        return obstacles
    return ObstacleSet([replace(o, vx=0.0, vy=0.0) if o.speed < still else o for o in obstacles.obstacles])


def cautious_speed(cfg: MPCConfig, x0, obstacles: ObstacleSet) -> float:
    """The desired speed, lowered next to tracked people ahead or beside: a standing
    person can step out at walking speed, and a slow robot can stop or back off in the
    time left. People more than people_behind behind the robot do not count: driving on
    opens the gap to them, and a crawl only lets them close it."""
    c = cfg
    h = (math.cos(x0[2]), math.sin(x0[2]))
    d = min((math.hypot(o.x - x0[0], o.y - x0[1]) for o in obstacles.obstacles
             if (o.x - x0[0]) * h[0] + (o.y - x0[1]) * h[1] >= -c.people_behind), default=math.inf)
    if d >= c.people_far:
        return c.speed
    f = max(0.0, d - c.people_near) / max(c.people_far - c.people_near, 1e-9)
    return c.people_speed + (c.speed - c.people_speed) * f
