"""Optimisation core (CasADi): the Husky's discrete dynamics and the optimal control
problems built on it (CIAO*'s convex-region OCP; the neural-potential SQP MPC: its
configuration, SQP, execution model, safety check, fallbacks, tight corners and passages and
control cycle in one file each).
"""

from npfield_ros1.mpc.config import MPCConfig
from npfield_ros1.mpc.controller import ExecutedPlan, NPFieldMPC
from npfield_ros1.mpc.dynamics import casadi_rk4
from npfield_ros1.mpc.errors import MPCError

__all__ = ["casadi_rk4", "ExecutedPlan", "MPCConfig", "MPCError", "NPFieldMPC"]
