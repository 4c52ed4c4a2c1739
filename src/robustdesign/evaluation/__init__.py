"""The judge: metrics, cost, requirement checks and the evaluator."""
from .._lazy import lazy_names
from .checks import Stability, linearized_radii, stability_of
from .evaluator import Evaluation, Failure, Evaluator, ModelEvaluation, SetEvaluation, evaluate
from .metrics import (compute_metrics, cost_formula, has_limit_cycle, max_torque, peak_to_peak,
                      rms_torque, set_cost, settling_time, torque_noise, total_cost,
                      worst_metrics)

#: The worst case over a box (``worstcase``, which imports the analysis' boxes), imported
#: on first use (PEP 562): an evaluation needs none of it.
__getattr__, __dir__ = lazy_names(__name__, dict.fromkeys(
    ("ModelVerdict", "WorstPerformance", "evaluate_model", "set_rule",
     "worst_case_performance"), "worstcase"))


__all__ = ["ModelVerdict", "WorstPerformance", "evaluate_model", "set_rule",
           "worst_case_performance", "Stability", "linearized_radii", "stability_of", "Evaluation", "Evaluator", "Failure",
           "ModelEvaluation", "SetEvaluation", "evaluate", "compute_metrics", "cost_formula",
           "has_limit_cycle", "max_torque", "peak_to_peak", "rms_torque", "set_cost",
           "settling_time", "torque_noise", "total_cost", "worst_metrics"]
