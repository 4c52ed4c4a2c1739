"""Figures of a fixed-order LMI design (:func:`robustdesign.design.lmi.fixed_order`)."""
from __future__ import annotations

import numpy as np

__all__ = ["plot_lmi_design"]


def plot_lmi_design(result, fig=None):
    """Convergence of the iteration and the closed-loop poles against the region.

    Left: ``max |z - c| / r`` over the vertices per phase-1 step and the
    certified H2 bound per phase-2 step.  Right: the poles of every member
    checked (``result.member_poles``) near ``z = 1``, with the region's
    boundary.

    Parameters
    ----------
    result : FixedOrderResult
    fig : matplotlib.figure.Figure, optional

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> from robustdesign.analysis.family import PlantFamily
    >>> from robustdesign.design.lmi import Region, fixed_order
    >>> r = fixed_order(PlantFamily.from_benchmark(sets=("nom",)), reference_pid(),
    ...                 Region(0.0, 0.9999), iters=1, stability_checks=False, verbose=False)
    >>> fig = plot_lmi_design(r)
    >>> [ax.get_xlabel() for ax in fig.axes]
    ['convex step', 'Re z']
    """
    import matplotlib.pyplot as plt

    if fig is None:
        fig = plt.figure(figsize=(10, 4), layout="constrained")
    ax, ax_p = fig.subplots(1, 2)
    steps = np.arange(1, len(result.history) + 1)
    for phase, label in ((1, "phase 1: max |z - c| / r"), (2, "phase 2: certified H2 bound")):
        sel = [i for i, (p, _) in enumerate(result.history) if p == phase]
        if sel:
            ax.plot(steps[sel], [result.history[i][1] for i in sel], "o-", label=label)
    ax.set_xlabel("convex step")
    ax.set_ylabel("objective")
    ax.set_title(f"{result.status}, order {result.info.get('order')}")
    ax.legend(fontsize=8)
    c, r = result.region.center, result.region.radius
    theta = np.linspace(-0.2, 0.2, 400)
    ax_p.plot(c + r * np.cos(theta), r * np.sin(theta), "k-", lw=1, label="region boundary")
    for poles in result.member_poles.values():
        ax_p.plot(poles.real, poles.imag, "x", ms=3, color="C0", alpha=0.5)
    ax_p.set_xlim(0.98, 1.0005)
    ax_p.set_ylim(-0.1, 0.1)
    ax_p.set_xlabel("Re z")
    ax_p.set_ylabel("Im z")
    ax_p.set_title(f"poles of {len(result.member_poles)} members, |z - {c:g}| < {r:g}")
    ax_p.legend(fontsize=8)
    return fig
