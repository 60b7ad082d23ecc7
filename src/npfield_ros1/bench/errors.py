from npfield_ros1.errors import NPFieldError


class BenchError(NPFieldError, ValueError):
    """A bad scenario file, set name, planner list or results directory (the message names it)."""
