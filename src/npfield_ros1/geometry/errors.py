"""Errors raised by :mod:`npfield_ros1.geometry`."""

from npfield_ros1.errors import NPFieldError


class GeometryError(NPFieldError, ValueError):
    """An invalid polygon, footprint file or pose; the message names the offending item."""
