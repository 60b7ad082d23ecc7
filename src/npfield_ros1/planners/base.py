"""The plugin interfaces and the data they exchange (all in the ``map`` frame)."""

import abc
import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from npfield_ros1.geometry import ObstacleSet
from npfield_ros1.maps import GridMap


@dataclass
class RobotState:
    """Robot state in the map frame."""

    x: float  # m
    y: float  # m
    theta: float  # rad
    v: float = 0.0  # m/s, forward speed
    w: float = 0.0  # rad/s

    def as_array(self) -> np.ndarray:
        return np.array([self.x, self.y, self.theta, self.v])


@dataclass
class VelocityCommand:
    """A cmd_vel: forward speed [m/s] and yaw rate [rad/s]."""

    v: float = 0.0
    w: float = 0.0


@dataclass
class World:
    """What a local planner sees at one control cycle."""

    grid: GridMap  # occupancy in the map frame (origin = lower-left corner of cell 0, 0)
    obstacles: ObstacleSet = field(default_factory=ObstacleSet)  # tracked moving obstacles (map frame)
    t: float = 0.0  # s, time of this cycle
    # s from t until this cycle's command reaches the base (its compute and transport):
    # the caller's measure; meanwhile the base goes on with the previous command
    delay: float = 0.0


@dataclass
class PlanResult:
    """A global plan: ``success`` False (with ``message``) when no path exists."""

    success: bool
    path: Optional[np.ndarray] = None  # (N, 2) map frame [m]
    cost: float = math.inf  # path length [m]
    message: str = ""
    expansions: int = 0


class GlobalPlanner(abc.ABC):
    """nav_core::BaseGlobalPlanner: makePlan."""

    @abc.abstractmethod
    def make_plan(self, grid: GridMap, start, goal) -> PlanResult:
        """start, goal: (x, y[, theta]) map frame."""


class LocalPlanner(abc.ABC):
    """nav_core::BaseLocalPlanner: setPlan, computeVelocityCommands, isGoalReached."""

    @abc.abstractmethod
    def set_plan(self, path) -> None:
        """path: (N, 2) map frame [m]."""

    @abc.abstractmethod
    def compute_velocity_commands(self, state: RobotState, world: World):
        """Returns (VelocityCommand, info dict with at least 'status' and 'predicted' (K, 4))."""

    @abc.abstractmethod
    def is_goal_reached(self, state: RobotState) -> bool:
        ...


def plan_dt(planner) -> float:
    """Seconds between the poses of a local plugin's predicted plan (its stage), for
    drawing the walkers' predicted boxes at the same times; 0.5 s (the models' step) if the
    plugin's config does not say."""
    cfg = getattr(planner, "cfg", None)
    for section in ("mpc", "mppi", "ciao"):
        dt = getattr(getattr(cfg, section, None), "dt", None)
        if dt:
            return float(dt)
    return 0.5
