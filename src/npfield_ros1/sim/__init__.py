"""ROS-free simulation: closed-loop episodes of a local planner in a map with moving
obstacles, with exact footprint collision checks. The ROS simulator nodes and the
benchmarks build on it."""

from npfield_ros1.sim.closed_loop import EpisodeResult, run_episode
from npfield_ros1.sim.errors import SimError

__all__ = ["EpisodeResult", "SimError", "run_episode"]
