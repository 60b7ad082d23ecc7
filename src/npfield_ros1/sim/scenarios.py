"""Seeded test scenes for closed-loop runs: (grid, start, goal, walkers)."""

import math

import numpy as np

from npfield_ros1.geometry import MovingObstacle
from npfield_ros1.maps import GridMap, city_map, office_map
from npfield_ros1.potential import occupancy_mask, sdf_cells
from npfield_ros1.sim.errors import SimError

SCENARIOS = ("corridor_crossing", "head_on", "wall_detour", "office", "city")


def _corridor(length=12.0, width=6.0):
    data = np.zeros((int(width * 10), int(length * 10)), np.int8)
    data[0, :] = data[-1, :] = 100
    return GridMap(data, 0.1)


def _free_far_pair(grid: GridMap, rng, min_dist=6.0, clearance=0.7):
    from scipy import ndimage

    # The map's edge counts as a wall: beyond it is unknown, where no plan may go (a goal
    # 0.4 m from the edge cannot be reached heading out: the body is 1.0 m long).
    sdf_m = sdf_cells(occupancy_mask(grid.data), edge_occupied=True) * grid.resolution
    # Both ends in the largest region the robot's circle can reach (Theta*'s inflation).
    labels, n = ndimage.label(sdf_m > 0.33)
    if n == 0:
        raise SimError("no free space for the robot in this map")
    biggest = np.argmax(np.bincount(labels.ravel())[1:]) + 1
    rr, cc = np.nonzero((labels == biggest) & (sdf_m > clearance))
    for _ in range(500):
        i, j = rng.integers(len(rr), size=2)
        a = np.array([(cc[i] + 0.5) * 0.1, (rr[i] + 0.5) * 0.1])
        b = np.array([(cc[j] + 0.5) * 0.1, (rr[j] + 0.5) * 0.1])
        if np.hypot(*(a - b)) >= min_dist:
            return a, b
    raise SimError("no free start/goal pair in this map")


def make_scenario(name: str, seed: int):
    """Returns grid (map frame), start (x, y, theta), goal (x, y), walkers at t = 0."""
    rng = np.random.default_rng(seed)
    if name == "corridor_crossing":
        grid = _corridor()
        x = rng.uniform(5.0, 7.0)
        meet = (x - 1.0) / 0.4  # when the robot gets there at its nominal speed
        walkers = [MovingObstacle(x, 3.0 - 0.3 * meet + rng.uniform(-0.5, 0.5), math.pi / 2, 0.0, 0.3)]
        return grid, (1.0, 3.0, 0.0), (11.0, 3.0), walkers
    if name == "head_on":
        grid = _corridor()
        y = 3.0 + rng.uniform(-0.3, 0.3)
        return grid, (1.0, 3.0, 0.0), (11.0, 3.0), [MovingObstacle(11.5, y, math.pi, -0.3, 0.0)]
    if name == "wall_detour":
        data = np.zeros((60, 100), np.int8)
        top = int(rng.integers(30, 42))
        data[0:top, 48:52] = 100
        return GridMap(data, 0.1), (1.0, 1.0, 0.0), (9.0, 1.0), []
    if name in ("office", "city"):
        gen = office_map if name == "office" else city_map
        grid = gen(rng, 12.8, 0.1)
        a, b = _free_far_pair(grid, rng)
        walkers = []
        sdf_m = sdf_cells(occupancy_mask(grid.data)) * grid.resolution
        for _ in range(40):
            if len(walkers) == 2:
                break
            # A walker crossing the straight start-goal line, starting 1.5-3 m to its side
            # in free space, timed to reach the line about when the robot does.
            t = rng.uniform(0.3, 0.7)
            p = a + t * (b - a)
            th = math.atan2(*(b - a)[::-1]) + math.pi / 2 + rng.uniform(-0.5, 0.5)
            back = p - rng.uniform(1.5, 3.0) * np.array([math.cos(th), math.sin(th)])
            r, c = int(back[1] / grid.resolution), int(back[0] / grid.resolution)
            if not (0 <= r < grid.shape[0] and 0 <= c < grid.shape[1]) or sdf_m[r, c] < 0.5:
                continue
            walkers.append(MovingObstacle(back[0], back[1], th, 0.3 * math.cos(th), 0.3 * math.sin(th)))
        heading = math.atan2(*(b - a)[::-1])
        return grid, (a[0], a[1], heading), (b[0], b[1]), walkers
    raise SimError("unknown scenario %r (known: %s)" % (name, ", ".join(SCENARIOS)))
