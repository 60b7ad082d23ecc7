"""Errors raised by :mod:`npfield_ros1.models`."""


class ModelError(ValueError):
    """Bad model input, a mismatched or damaged checkpoint, or a bad training setup."""
