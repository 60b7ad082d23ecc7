from npfield_ros1.errors import NPFieldError


class CostmapError(NPFieldError, ValueError):
    """Bad costmap configuration or input (the message names the field, layer or topic)."""
