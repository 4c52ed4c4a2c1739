"""Figures drawn from result objects; nothing is computed in this package.

Every function takes result objects and an optional matplotlib ``Figure`` (or
``Axes``) and returns the figure.
"""
from .analysis import plot_bode, plot_family_response, plot_margins, plot_nichols
from .evaluation import plot_evaluation, plot_sequence
from .tune import plot_convergence

__all__ = ["plot_evaluation", "plot_sequence", "plot_family_response", "plot_bode",
           "plot_nichols", "plot_margins", "plot_convergence"]
