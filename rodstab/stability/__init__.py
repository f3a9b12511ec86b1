"""Linear stability of planar rod equilibria under follower loads (Chebyshev collocation).

Layers, lowest first: `cheb` (spectral kernels) <- `base_state` (static equilibrium, continuation)
<- `linear` (perturbation operators M, C, K) <- `eigen` (spectra, trusted modes)
<- `bifurcation` (critical loads and stability boundaries) <- `paths` (eigenvalue paths
along a branch, through folds) <- `commands` (CLI: spectrum, modes, paths, boundary).
"""
from .bifurcation import (Boundary, CriticalPoint, boundary, critical_load, default_param,
                          resolution, stability_boundary)
from .eigen import Spectrum, spectrum
from .paths import EigenPath, eigen_paths

__all__ = ["Boundary", "CriticalPoint", "boundary", "critical_load", "default_param",
           "resolution", "stability_boundary", "Spectrum", "spectrum", "EigenPath", "eigen_paths"]
