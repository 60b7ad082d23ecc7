"""Errors raised by :mod:`npfield_ros1.maps`."""

from npfield_ros1.errors import NPFieldError


class MapError(NPFieldError, ValueError):
    """A map file or generator request that cannot be turned into a grid; names the file/line/field."""
