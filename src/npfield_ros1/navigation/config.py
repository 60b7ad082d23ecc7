"""The navigator's parameters: move_base's names and meanings, validated.

Defaults follow move_base (and Husky's ``husky_navigation`` where it sets them); each
says why it is what it is.
"""

import math
from dataclasses import dataclass, field
from typing import List

from npfield_ros1.config import ConfigError

RECOVERY_NAMES = ("clear_costmaps", "rotate", "back_up")
DEFAULT_FOOTPRINT = [[-0.5, -0.33], [0.5, -0.33], [0.5, 0.33], [-0.5, 0.33]]  # Husky, base_link [m]


def _check(ok: bool, message: str) -> None:
    if not ok:
        raise ConfigError(message)


@dataclass
class RotateConfig:
    speed: float = 0.8  # rad/s: under the MPC's 1 rad/s, so the shim never clips the turn
    angle: float = 2 * math.pi  # rad turned: one full turn lets the laser see all around (move_base's rotate_recovery)
    timeout_factor: float = 2.0  # x the nominal turn time before giving up (wheel slip, ramps)

    def __post_init__(self):
        _check(self.speed > 0 and self.angle > 0 and self.timeout_factor >= 1,
               "recovery.rotate: speed > 0, angle > 0 and timeout_factor >= 1 required")


@dataclass
class BackUpConfig:
    distance: float = 0.3  # m: enough to free the front of the footprint from a wall it touched
    speed: float = 0.1  # m/s: slow, the laser does not see behind the Husky
    check_ahead: float = 0.1  # m behind the robot the footprint must be free before each cycle's motion
    timeout_factor: float = 2.0  # x distance / speed before giving up

    def __post_init__(self):
        _check(self.distance > 0 and self.speed > 0 and self.check_ahead > 0 and self.timeout_factor >= 1,
               "recovery.back_up: distance, speed, check_ahead > 0 and timeout_factor >= 1 required")


@dataclass
class RecoveryConfig:
    rotate: RotateConfig = field(default_factory=RotateConfig)
    back_up: BackUpConfig = field(default_factory=BackUpConfig)


@dataclass
class NavigatorConfig:
    controller_frequency: float = 10.0  # Hz: the MPC's control period is 0.1 s
    planner_frequency: float = 0.0  # Hz of global re-planning; 0: only for a new goal and after a failure (move_base)
    planner_patience: float = 5.0  # s of failed planning before the recovery behaviours (move_base)
    controller_patience: float = 5.0  # s without a valid command: longer than a walker takes to cross in front
    max_planning_retries: int = -1  # failed plans before recovery; -1: patience alone decides (move_base)
    oscillation_timeout: float = 10.0  # s allowed without moving oscillation_distance; 0 disables
    oscillation_distance: float = 0.5  # m of progress that resets the oscillation timer (move_base)
    recovery_behavior_enabled: bool = True
    recovery_behaviors: List[str] = field(default_factory=lambda: list(RECOVERY_NAMES))  # tried in this order
    # m centre to centre: a moving tracked walker this close holds the recovery behaviours
    # off (a rotation or back-up cannot dodge; the local planner's escapes do)
    recovery_walker_range: float = 3.0
    # m/s: slower tracks stand (the MPC's still_speed); a recovery's rotation or back-up is
    # checked against their boxes as against walls, so a person standing by a stuck robot
    # does not hold its recoveries off for good
    recovery_still_speed: float = 0.15
    xy_goal_tolerance: float = 0.2  # m, Husky's base_local_planner value
    yaw_goal_tolerance: float = 0.1  # rad, Husky's value
    footprint: list = field(default_factory=lambda: [list(p) for p in DEFAULT_FOOTPRINT])  # base_link polygon [m]
    recovery: RecoveryConfig = field(default_factory=RecoveryConfig)

    def __post_init__(self):
        _check(self.controller_frequency > 0, "controller_frequency must be > 0, got %r" % self.controller_frequency)
        for name in ("planner_frequency", "planner_patience", "controller_patience", "oscillation_timeout",
                     "oscillation_distance", "recovery_walker_range", "recovery_still_speed"):
            v = getattr(self, name)
            _check(math.isfinite(v) and v >= 0, "%s must be a finite number >= 0, got %r" % (name, v))
        _check(self.max_planning_retries >= -1, "max_planning_retries must be >= -1, got %r" % self.max_planning_retries)
        _check(self.xy_goal_tolerance > 0 and self.yaw_goal_tolerance > 0,
               "xy_goal_tolerance and yaw_goal_tolerance must be > 0")
        for name in self.recovery_behaviors:
            _check(name in RECOVERY_NAMES, "recovery_behaviors: unknown behaviour %r (known: %s)" % (
                name, ", ".join(RECOVERY_NAMES)))
        fp = self.footprint
        _check(isinstance(fp, (list, tuple)) and len(fp) >= 3 and all(len(p) == 2 for p in fp),
               "footprint: at least three [x, y] vertices required")
        _check(all(math.isfinite(float(v)) for p in fp for v in p), "footprint: vertices must be finite")

    @property
    def control_period(self) -> float:
        return 1.0 / self.controller_frequency
