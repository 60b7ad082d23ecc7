"""Errors raised by :mod:`npfield_ros1.mpc`."""

from npfield_ros1.errors import NPFieldError


class MPCError(NPFieldError, RuntimeError):
    """Bad MPC input or model (solver trouble is a flagged result, not an error)."""
