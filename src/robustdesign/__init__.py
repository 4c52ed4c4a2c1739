"""robustdesign: robust control design around the four-mass flexible arm benchmark.

The names below are imported on first use (``rd.PlantFamily`` loads
``robustdesign.analysis``), so that ``robustdesign evaluate`` does not pay
for the analysis and design tools it does not run.
"""
from ._lazy import lazy_names

#: public name -> the module that defines it
_WHERE = {
    "DefinitionError": "benchmark", "load_benchmark": "benchmark",
    "ControllerError": "controller", "DiscreteController": "controller",
    "NonlinearController": "controller", "load_controller": "controller",
    "reference_pid": "controller",
    "LinearPlant": "plant", "Plant": "plant",
    "Run": "simulate", "RunResult": "simulate", "Sequence": "simulate",
    "Simulator": "simulate", "build_sequence": "simulate",
    "FamilyMember": "analysis", "MarginReport": "analysis", "PlantFamily": "analysis",
    "balanced_truncation": "analysis", "c2d": "analysis", "d2c": "analysis",
    "fractional_delay": "analysis", "margins": "analysis",
    "UncertainParameter": "analysis", "UncertaintyBox": "analysis",
    "robust_stability": "analysis", "plant_member": "analysis", "as_family": "analysis",
    "PlantError": "analysis", "ModelBox": "analysis",
    "Evaluation": "evaluation", "Evaluator": "evaluation", "evaluate": "evaluation",
}

__all__ = list(_WHERE)
__version__ = "0.1.0"


__getattr__, __dir__ = lazy_names(__name__, _WHERE)
