"""The base of every error this package raises on purpose.

Each subpackage has its own error class (``<subpackage>/errors.py``) and configuration
validation raises :class:`npfield_ros1.config.ConfigError`; all derive from
:class:`NPFieldError`, so a caller (the ``npfield`` CLI, a node) can tell a bad input it
should report in one line from a bug it should not hide.
"""


class NPFieldError(Exception):
    """An input, file or configuration this package refuses; the message names it."""
