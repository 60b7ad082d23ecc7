"""Errors raised by :mod:`npfield_ros1.tracking`."""

from npfield_ros1.errors import NPFieldError


class TrackingError(NPFieldError, ValueError):
    """Bad input to the tracker (the message names what)."""
