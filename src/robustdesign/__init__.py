"""robustdesign: robust control design around the four-mass flexible arm benchmark."""
from .benchmark import DefinitionError, load_benchmark
from .controller import (ControllerError, DiscreteController, NonlinearController,
                         load_controller, reference_pid)
from .plant import LinearPlant, Plant
from .simulate import Run, RunResult, Sequence, Simulator, build_sequence

__all__ = ["DefinitionError", "load_benchmark", "ControllerError", "DiscreteController",
           "NonlinearController", "load_controller", "reference_pid", "LinearPlant", "Plant",
           "Run", "RunResult", "Sequence", "Simulator", "build_sequence"]
__version__ = "0.1.0"
