"""Linear analysis of the loop: plant families, discretization, closed loop, margins."""
from .discrete import closed_loop_matrix, spectral_radius, zoh
from .family import FamilyMember, PlantFamily

__all__ = ["closed_loop_matrix", "spectral_radius", "zoh", "FamilyMember", "PlantFamily"]
