"""Errors raised by :mod:`npfield_ros1.sim`."""

from npfield_ros1.errors import NPFieldError


class SimError(NPFieldError, ValueError):
    """An unknown scenario or a map the simulator cannot place the robot in."""
