"""Errors raised by :mod:`npfield_ros1.potential`."""

from npfield_ros1.errors import NPFieldError


class PotentialError(NPFieldError, ValueError):
    """Invalid grid, parameters or pose for a reference potential."""
