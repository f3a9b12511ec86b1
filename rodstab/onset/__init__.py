"""Time-domain onset detection: critical loads from simulations alone (`detect`), with the
growth rates and frequencies of small perturbations from the matrix pencil (`pencil`)."""
from .detect import Hysteresis, Onset, Probe, find_onset, probe, sweep_down
from .pencil import Exponents, leading, matrix_pencil

__all__ = ["Hysteresis", "Onset", "Probe", "find_onset", "probe", "sweep_down", "Exponents",
           "leading", "matrix_pencil"]
