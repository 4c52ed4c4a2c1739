"""Figures drawn from result objects; nothing is computed in this package.

Every function takes result objects and an optional matplotlib ``Figure`` (or
``Axes``) and returns the figure.
"""
from .analysis import plot_bode, plot_family_response, plot_margins, plot_nichols
from .design import plot_poles
from .evaluation import plot_evaluation, plot_sequence
from .hinf import plot_hinf, plot_loopshape
from .lmi import plot_lmi_design
from .qft import plot_bounds, plot_qft_nichols, plot_templates
from .comparison import plot_controller_bode, plot_cost_terms, plot_time_responses
from .tune import plot_convergence

__all__ = ["plot_evaluation", "plot_sequence", "plot_family_response", "plot_bode",
           "plot_nichols", "plot_margins", "plot_hinf", "plot_loopshape", "plot_lmi_design",
           "plot_templates", "plot_bounds", "plot_qft_nichols", "plot_time_responses",
           "plot_controller_bode", "plot_cost_terms", "plot_convergence", "plot_poles"]
