"""MPPI baseline (torch, on top of the maintained ``pytorch-mppi`` package).

Critics are small plugins resolved by name from config (as in nav2's MPPI): each maps
sampled states (K, 4) and controls (K, 2) at step t to costs (K,). torch stays in this
subpackage and in :mod:`npfield_ros1.models`.
"""

from npfield_ros1.mppi.controller import CRITICS, MPPIConfig, MPPIController, MPPIScene

__all__ = ["CRITICS", "MPPIConfig", "MPPIController", "MPPIScene"]
