"""Optimisation core (CasADi): the Husky's discrete dynamics and the optimal control
problems built on it (CIAO*'s convex-region OCP; the neural-potential SQP MPC).

casadi is imported in this subpackage only.
"""

from npfield_ros1.mpc.controller import LocalWindow, MPCConfig, MPCError, NPFieldMPC, crop_window
from npfield_ros1.mpc.dynamics import casadi_rk4

__all__ = ["casadi_rk4", "LocalWindow", "MPCConfig", "MPCError", "NPFieldMPC", "crop_window"]
