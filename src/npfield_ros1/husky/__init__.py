"""The Husky base side: the driver shim's logic between a planner's cmd_vel and the
husky_velocity_controller (limits, watchdog, e-stop latch, bad-command filter)."""

from npfield_ros1.husky.shim import HuskyShim, HuskyShimConfig

__all__ = ["HuskyShim", "HuskyShimConfig"]
