"""Errors of the navigation core."""

from npfield_ros1.errors import NPFieldError


class NavigationError(NPFieldError, ValueError):
    """A bad navigation parameter, goal or input; the message names the field."""
