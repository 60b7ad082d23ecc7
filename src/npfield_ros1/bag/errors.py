"""Errors raised by :mod:`npfield_ros1.bag`."""

from npfield_ros1.errors import NPFieldError


class BagError(NPFieldError, RuntimeError):
    """An unreadable bag or message (names the file and the topic)."""
