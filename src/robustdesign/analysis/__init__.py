"""Linear analysis of the loop: discretization, closed loop, margins."""
from .discrete import closed_loop_matrix, spectral_radius, zoh

__all__ = ["closed_loop_matrix", "spectral_radius", "zoh"]
