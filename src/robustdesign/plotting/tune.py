"""Convergence of a direct tuning run (:func:`robustdesign.design.tune`)."""
from __future__ import annotations

import numpy as np

__all__ = ["plot_convergence"]


def plot_convergence(result, fig=None):
    """Best cost meeting the requirements, best penalized objective, step size.

    Penalized values of 1000 and more (unstable candidates) are left out.

    Parameters
    ----------
    result : TuneResult
        The outcome of ``tune``; its ``history`` is drawn.
    fig : matplotlib.figure.Figure, optional
        Figure to draw into.

    Examples
    --------
    >>> from robustdesign.design import pid_structure, tune
    >>> res = tune(pid_structure(), budget=6, popsize=6, backend="serial", callback=None)
    >>> fig = plot_convergence(res)
    >>> [ax.get_ylabel() for ax in fig.axes]
    ['cost', 'step size sigma']
    """
    import matplotlib.pyplot as plt

    if fig is None:
        fig = plt.figure(figsize=(8, 5), layout="constrained")
    ax, ax_s = fig.subplots(2, 1, sharex=True, height_ratios=[3, 1])
    h = result.history
    n = np.array([g.evaluations for g in h])
    cost = np.array([np.nan if g.best_cost is None else g.best_cost for g in h])
    f = np.array([g.best_f for g in h])
    gen = np.array([g.generation_best for g in h])
    ax.plot(n, cost, lw=1.5, drawstyle="steps-post", label="best cost, requirements met")
    ax.plot(n, np.where(f < 1e3, f, np.nan), lw=0.8, ls="--", drawstyle="steps-post",
            label="best penalized objective")
    ax.plot(n, np.where(gen < 1e3, gen, np.nan), ".", ms=3, alpha=0.6,
            label="best of each generation")
    ax.set_ylabel("cost")
    ax.set_title(f"{result.target}: {result.structure.name} (order {result.structure.order})")
    ax.legend(fontsize=8)
    ax_s.semilogy(n, [g.sigma for g in h], lw=0.8, color="C2")
    ax_s.set_ylabel("step size sigma")
    ax_s.set_xlabel("candidate evaluations")
    for a in (ax, ax_s):
        a.grid(True, alpha=0.3)
    return fig
