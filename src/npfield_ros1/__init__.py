"""npfield_ros1: Dynamic Neural Potential Field local planning for Clearpath Husky robots.

Everything under this package except :mod:`npfield_ros1.ros` is ROS-free: it imports
and runs without ``rospy`` so it can be used offline, from the CLI and in unit tests.
Import direction: geometry and potential <- maps <- dataset (the offline generator) <-
models (torch; training and evaluation read datasets, the inference API does not) <- mpc
(casadi; its DynamicMLP export also reads torch weights) <- planners <- costmap, sim and
bench <- ros. torch is imported by models, mppi and mpc.export only.
"""

__version__ = "0.1.0"
