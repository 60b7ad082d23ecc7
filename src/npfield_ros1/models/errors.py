"""Errors raised by :mod:`npfield_ros1.models`."""

from npfield_ros1.errors import NPFieldError


class ModelError(NPFieldError, ValueError):
    """Bad model input, a mismatched or damaged checkpoint, or a bad training setup."""
