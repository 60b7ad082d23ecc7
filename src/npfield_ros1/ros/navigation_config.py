"""The navigation node's parameters: move_base's names at the top of its private
namespace (``~controller_frequency``, ``~recovery_behaviors``, ...) split into the node's
own config and the navigator's."""

import dataclasses
from dataclasses import dataclass

from npfield_ros1.config import ConfigError, from_dict
from npfield_ros1.navigation import NavigatorConfig

# move_base's recovery plugin types -> this navigator's behaviours.
RECOVERY_TYPES = {
    "clear_costmap_recovery/ClearCostmapRecovery": "clear_costmaps",
    "rotate_recovery/RotateRecovery": "rotate",
    "npfield_ros1/BackUpRecovery": "back_up",
}


@dataclass
class NavigationNodeConfig:
    base_global_planner: str = "npfield_ros1/ThetaStar"  # move_base's parameter; Theta* is the package's global plugin
    base_local_planner: str = "npfield_ros1/NPFieldGPT"  # the paper's planner; DynamicMLP, StaticMLP, MPPI, CIAO* too
    planners_config: str = ""  # planners YAML; empty: the package's config/planners.yaml
    transform_tolerance: float = 0.5  # s: older tf or odometry stops the robot (Husky's costmap value)
    global_frame: str = "map"  # goals, plans and the global costmap
    robot_base_frame: str = "base_link"
    odom_topic: str = "odometry/filtered"  # the Husky EKF's output: the robot's velocity
    obstacles_topic: str = "obstacles"  # the tracker's DynamicObstacleArray
    obstacles_timeout: float = 0.5  # s: older tracks are not predicted (the dynamic layer's max_age)
    local_costmap_offset: float = 0.25  # fraction of the local window the robot may be off its centre before it is stale
    stop_cycles: int = 3  # zero cmd_vel sent after a goal ends, then silence (twist_mux's other inputs take over)
    service_timeout: float = 1.0  # s to wait for the costmaps' clear_costmap services
    potential_step: int = 1  # horizon step (1..H) of ~potential: 1 is where the walkers are 0.5 s ahead
    potential_rate: float = 0.5  # Hz of ~potential while subscribed (a field is 625 model poses); 0: off
    odometry_sync_window: float = 0.03  # s: longest odometry interval cycles start on (a 50 Hz EKF's is 0.02); 0: plain tick

    def __post_init__(self):
        if not (self.transform_tolerance > 0 and self.obstacles_timeout > 0 and 0 < self.local_costmap_offset < 0.5
                and self.stop_cycles >= 1 and self.service_timeout > 0 and self.potential_step >= 1
                and self.potential_rate >= 0 and 0 <= self.odometry_sync_window <= 0.1):
            raise ConfigError("~transform_tolerance, ~obstacles_timeout, ~service_timeout > 0, 0 < "
                              "~local_costmap_offset < 0.5, ~stop_cycles >= 1, ~potential_step >= 1, ~potential_rate >= 0 and 0 <= "
                              "~odometry_sync_window <= 0.1 required")
        for name in ("base_global_planner", "base_local_planner", "global_frame", "robot_base_frame"):
            if not getattr(self, name):
                raise ConfigError("~%s must not be empty" % name)


def _recovery_names(value, where):
    """Names, or move_base's list of {name, type} entries."""
    if not isinstance(value, (list, tuple)):
        raise ConfigError("%s.recovery_behaviors: expected a list" % where)
    out = []
    for i, item in enumerate(value):
        if isinstance(item, dict):
            kind = item.get("type", "")
            if kind not in RECOVERY_TYPES:
                raise ConfigError("%s.recovery_behaviors[%d]: unknown type %r (known: %s)" % (
                    where, i, kind, ", ".join(sorted(RECOVERY_TYPES))))
            out.append(RECOVERY_TYPES[kind])
        else:
            out.append(item)
    return out


def read_config(params: dict, where: str = "move_base"):
    """(NavigationNodeConfig, NavigatorConfig) from the private parameters; other keys
    (the costmaps' namespaces, plugin sections, roslaunch's) are not the node's."""
    params = dict(params or {})
    node_keys = {f.name for f in dataclasses.fields(NavigationNodeConfig)}
    nav_keys = {f.name for f in dataclasses.fields(NavigatorConfig)}
    nav = {k: v for k, v in params.items() if k in nav_keys}
    if "recovery_behaviors" in nav:
        nav["recovery_behaviors"] = _recovery_names(nav["recovery_behaviors"], where)
    if "footprint" not in nav:
        # move_base takes the footprint from its costmaps (costmap_common.yaml).
        fp = (params.get("local_costmap") or {}).get("footprint")
        if fp is not None:
            nav["footprint"] = fp
    for k in ("planner_frequency", "planner_patience", "controller_patience", "oscillation_timeout",
              "oscillation_distance", "controller_frequency", "xy_goal_tolerance", "yaw_goal_tolerance",
              "recovery_walker_range", "recovery_still_speed"):
        if isinstance(nav.get(k), int) and not isinstance(nav.get(k), bool):
            nav[k] = float(nav[k])  # roslaunch gives "10" as an int; move_base reads doubles
    node = {k: v for k, v in params.items() if k in node_keys}
    for k in ("transform_tolerance", "obstacles_timeout", "local_costmap_offset", "service_timeout",
              "odometry_sync_window"):
        if isinstance(node.get(k), int) and not isinstance(node.get(k), bool):
            node[k] = float(node[k])
    return from_dict(NavigationNodeConfig, node, where), from_dict(NavigatorConfig, nav, where)
