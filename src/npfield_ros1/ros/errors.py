"""Errors raised at the ROS message boundary."""


class RosInterfaceError(ValueError):
    """A malformed message or parameter; the message names the topic or parameter."""
