"""Nonlinear time-domain simulator: box scheme in space, generalized-alpha in time."""
from .integrator import RecordSpec, Trajectory, simulate
from .static import StaticState, static_state

__all__ = ["RecordSpec", "Trajectory", "simulate", "StaticState", "static_state"]
