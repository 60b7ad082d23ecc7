"""move_base-style planner plugins behind small ROS-free interfaces (nav_core's
BaseGlobalPlanner / BaseLocalPlanner), resolved by name from config:

| name | kind | implementation |
|---|---|---|
| ``npfield_ros1/ThetaStar`` | global | any-angle Theta* on the inflated grid |
| ``npfield_ros1/MPPI`` | local | pytorch-mppi with reference-potential critics |
| ``npfield_ros1/CIAOStar`` | local | convex inner approximation MPC (CasADi) |
| ``npfield_ros1/NPFieldGPT`` etc. | local | the neural-potential MPC |
"""

from npfield_ros1.planners.base import (GlobalPlanner, LocalPlanner, PlanResult, RobotState, VelocityCommand, World,
                                        plan_dt)
from npfield_ros1.planners.errors import PlannerError
from npfield_ros1.planners.registry import create_planner, known_planners, planner_config, register

__all__ = ["plan_dt", "GlobalPlanner", "LocalPlanner", "PlanResult", "PlannerError", "RobotState", "VelocityCommand", "World",
           "create_planner", "known_planners", "planner_config", "register"]
