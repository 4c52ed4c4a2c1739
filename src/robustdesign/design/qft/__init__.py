"""Quantitative feedback theory: templates, bounds and Nichols loop shaping."""
from .bounds import (Bound, BoundSet, ControlEffort, InputDisturbance, RobustStability,
                     Sensitivity, Spec, ToolDisturbance, allowed_magnitudes, compute_bounds)
from .templates import CHANNELS, Templates, gear_grid_family

__all__ = ["Templates", "CHANNELS", "gear_grid_family", "Spec", "RobustStability", "Sensitivity",
           "InputDisturbance", "ToolDisturbance", "ControlEffort", "Bound", "BoundSet",
           "allowed_magnitudes", "compute_bounds"]
from .shaping import (LoopController, LoopShape, QFTResult, automatic_loop_shaping,
                      loop_against_bounds)

__all__ += ["LoopController", "LoopShape", "QFTResult", "loop_against_bounds",
            "automatic_loop_shaping"]
from .family import QFTFamilyDesign, design_qft_family

__all__ += ["QFTFamilyDesign", "design_qft_family"]
