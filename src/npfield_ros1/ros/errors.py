"""Errors raised at the ROS message boundary."""

from npfield_ros1.errors import NPFieldError


class RosInterfaceError(NPFieldError, ValueError):
    """A malformed message or parameter; the message names the topic or parameter."""


class DemoError(RosInterfaceError):
    """The demo's stack did not come up or recorded nothing (names the log to read)."""
