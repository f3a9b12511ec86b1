"""Nonlinear time-domain simulator: box scheme in space, generalized-alpha in time; its planar
and 3D rest states."""
from .integrator import RecordSpec, Stepper, Trajectory, simulate
from .static import StaticState, static_state
from .static3d import SpatialRest, spatial_rest_state

__all__ = ["RecordSpec", "Stepper", "Trajectory", "simulate", "StaticState", "static_state",
           "SpatialRest", "spatial_rest_state"]
