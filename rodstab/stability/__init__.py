"""Linear stability of planar rod equilibria under follower loads (Chebyshev collocation).

Layers, lowest first: `cheb` (spectral kernels) <- `base_state` (static equilibrium, continuation)
<- `linear` (perturbation operators M, C, K) <- `eigen` (spectra, trusted modes)
<- `bifurcation` (critical loads and stability boundaries).
"""
from .bifurcation import CriticalPoint, critical_load, default_param, stability_boundary
from .eigen import Spectrum, spectrum

__all__ = ["CriticalPoint", "critical_load", "default_param", "stability_boundary", "Spectrum",
           "spectrum"]
