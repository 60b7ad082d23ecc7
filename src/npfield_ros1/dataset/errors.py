"""Errors raised by :mod:`npfield_ros1.dataset`."""

from npfield_ros1.errors import NPFieldError


class DatasetError(NPFieldError, ValueError):
    """A bad dataset recipe, an unusable map source, or a damaged dataset directory."""
