"""Errors raised by :mod:`npfield_ros1.planners`."""

from npfield_ros1.errors import NPFieldError


class PlannerError(NPFieldError, ValueError):
    """Bad planner name, planners file section or input."""
