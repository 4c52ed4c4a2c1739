"""Linear analysis of the loop: plant families, discretization, controller algebra, margins."""
from .convert import (Reduction, balanced_truncation, c2d, d2c, feedback, loop,
                      minimal_realization, parallel, series)
from .discrete import closed_loop_matrix, spectral_radius, zoh
from .family import FamilyMember, PlantFamily

__all__ = ["closed_loop_matrix", "spectral_radius", "zoh", "FamilyMember", "PlantFamily",
           "Reduction", "balanced_truncation", "c2d", "d2c", "feedback", "loop",
           "minimal_realization", "parallel", "series"]
