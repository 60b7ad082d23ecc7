"""Errors raised by :mod:`npfield_ros1.geometry`."""


class GeometryError(ValueError):
    """An invalid polygon, footprint file or pose; the message names the offending item."""
