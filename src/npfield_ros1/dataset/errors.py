"""Errors raised by :mod:`npfield_ros1.dataset`."""


class DatasetError(ValueError):
    """A bad dataset recipe, an unusable map source, or a damaged dataset directory."""
