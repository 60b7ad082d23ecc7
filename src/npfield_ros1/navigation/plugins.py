"""The planner plugins a navigator drives, built from a planners YAML by registry name,
with move_base's goal tolerances put into the local plugin's ``goal`` section."""

from npfield_ros1.config import ConfigError
from npfield_ros1.navigation.errors import NavigationError
from npfield_ros1.planners.errors import PlannerError
from npfield_ros1.planners.registry import create_planner, planner_config


def local_planner_config(name: str, path, xy_goal_tolerance: float, yaw_goal_tolerance: float) -> dict:
    cfg = planner_config(name, path)
    goal = dict(cfg.get("goal") or {})
    goal["xy_tolerance"] = float(xy_goal_tolerance)
    goal["yaw_tolerance"] = float(yaw_goal_tolerance)
    cfg["goal"] = goal
    return cfg


def create_planners(global_name: str, local_name: str, path, xy_goal_tolerance: float, yaw_goal_tolerance: float,
                    footprint=None):
    """(global plugin, local plugin); errors name the parameter. ``footprint`` (the
    costmaps' polygon, given by the node) replaces the plugin section's: as in move_base,
    the local planner drives the footprint its costmap was built for, and the global
    path is checked for it."""
    try:
        gcfg = planner_config(global_name, path)
        try:
            if footprint is not None:  # the global path is checked for the same body (Theta*'s footprint_path)
                fp = dict(gcfg.get("footprint_path") or {}, footprint=[[float(x), float(y)] for x, y in footprint])
                global_planner = create_planner(global_name, dict(gcfg, footprint_path=fp))
            else:
                global_planner = create_planner(global_name, gcfg)
        except ConfigError as exc:
            if "footprint_path" not in str(exc) or "unknown field" not in str(exc):
                raise
            global_planner = create_planner(global_name, gcfg)  # a global plugin without a footprint check
    except (PlannerError, ConfigError) as exc:
        raise NavigationError("base_global_planner %r: %s" % (global_name, exc)) from None
    try:
        cfg = local_planner_config(local_name, path, xy_goal_tolerance, yaw_goal_tolerance)
        if footprint is not None:
            cfg["footprint"] = [[float(x), float(y)] for x, y in footprint]
        try:
            local_planner = create_planner(local_name, cfg)
        except ConfigError as exc:
            if "yaw_tolerance" not in str(exc):
                raise
            # A plugin whose goal section has no heading tolerance: the navigator's own goal
            # test applies yaw_goal_tolerance.
            del cfg["goal"]["yaw_tolerance"]
            local_planner = create_planner(local_name, cfg)
    except (PlannerError, ConfigError) as exc:
        raise NavigationError("base_local_planner %r: %s" % (local_name, exc)) from None
    return global_planner, local_planner
