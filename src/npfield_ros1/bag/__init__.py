"""Recorded runs (ROS 1 bags) read without ROS: rosbags' pure-Python reader and writer,
this package's message types registered from ``msg/``. :mod:`.run` reads a run back for
its report (:mod:`.report`); :mod:`.replay` re-runs a local planner on a run's recorded
inputs (:mod:`.stream` reads damaged bags as far as they go, :mod:`.inputs` and
:mod:`.state` rebuild the planner's inputs, :mod:`.output` writes the replay's bag)."""

from npfield_ros1.bag.errors import BagError
from npfield_ros1.bag.run import RunRecord, read_run, typestore

__all__ = ["BagError", "RunRecord", "read_run", "typestore"]
