"""Errors raised by :mod:`npfield_ros1.maps`."""


class MapError(ValueError):
    """A map file or generator request that cannot be turned into a grid; names the file/line/field."""
