"""Errors raised by :mod:`npfield_ros1.potential`."""


class PotentialError(ValueError):
    """Invalid grid, parameters or pose for a reference potential."""
