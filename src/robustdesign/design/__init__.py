"""Design methods: each module takes the benchmark (or a plant family) and returns a result."""
from .structures import (PID, Biquad, Fixed, Gain, Integrator, LeadLag, Structure,
                         augmented_structure, order_n_structure, pid_notch_structure,
                         pid_structure)
from .tune import TuneResult, tune

__all__ = ["PID", "Biquad", "Fixed", "Gain", "Integrator", "LeadLag", "Structure",
           "augmented_structure", "order_n_structure", "pid_notch_structure", "pid_structure",
           "TuneResult", "tune"]
