"""Figures of the robustness analysis over an uncertainty box.

Everything drawn here was computed by ``robustdesign.analysis.robust``
(a :class:`~robustdesign.analysis.robust.RadiusMap`).
"""
from __future__ import annotations

import numpy as np

__all__ = ["plot_radius_map", "plot_trade_off"]


def _axes(ax, figsize):
    """``(figure, axes)``: those of ``ax``, or a new constrained-layout figure of one axes."""
    import matplotlib.pyplot as plt

    if ax is not None:
        return ax.figure, ax
    return plt.subplots(figsize=figsize, layout="constrained")


def plot_radius_map(rmap, ax=None):
    """Closed-loop spectral radius over two parameters, the unit level drawn.

    Parameters
    ----------
    rmap : RadiusMap
        From ``RobustStability.radius_map()``.
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib Figure

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from robustdesign.analysis.robust import RadiusMap
    >>> g = np.linspace(0.7, 1.3, 5)
    >>> m = RadiusMap("C", "M2", "k1", "Jm", g, g, np.add.outer(g, g) / 2, 4, 1.3, 1.0)
    >>> len(plot_radius_map(m).axes)
    2
    """
    fig, ax = _axes(ax, (6.4, 4.8))
    X, Y = np.meshgrid(rmap.x, rmap.y)
    # rasterized: a 41 x 41 mesh is an image in the SVG, not 1,681 vector quadrilaterals
    mesh = ax.pcolormesh(X, Y, rmap.radius, shading="auto", cmap="viridis", rasterized=True)
    fig.colorbar(mesh, ax=ax, label="closed-loop spectral radius")
    if rmap.radius.min() < 1 < rmap.radius.max():
        ax.contour(X, Y, rmap.radius, levels=[1.0], colors="red", linewidths=1.5)
    ax.plot([rmap.worst_x], [rmap.worst_y], marker="x", color="red", markersize=10,
            label="worst point found")
    ax.set_xlabel(f"factor {rmap.x_name}")
    ax.set_ylabel(f"factor {rmap.y_name}")
    ax.set_title(f"{rmap.controller} over box {rmap.box}: gear segment {rmap.segment + 1} "
                 "(red: |p| = 1)", fontsize=9)
    ax.legend(loc="upper right", fontsize=8)
    return fig


def plot_trade_off(points, box: str = "M2", ax=None, front=()):
    """Cost against robust-stability margin, one point per design.

    Parameters
    ----------
    points : sequence of ``(name, V, lower, upper, searched)``
        ``V`` the benchmark cost; ``lower`` the proven margin (None: none),
        ``upper`` the destabilizing scale found (None: none found up to
        ``searched``).  Each design is a segment from its proven to its found
        margin (an arrow where none was found), at its V.
    box : str
        The box's name, for the labels.
    ax : matplotlib Axes, optional
    front : sequence of ``(asked, V, lower, upper)``, optional
        The tuner's front: one controller tuned per margin ``asked`` on
        ``box`` (None: no box requirement), its V and its proven and found
        margins; drawn as a dotted line through the found margins (``+``),
        with the proven ones (small dots).

    Returns
    -------
    matplotlib Figure

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> fig = plot_trade_off([("a", 130.0, 1.1, 1.3, 2.0), ("b", 125.0, 0.9, None, 2.0)],
    ...                      front=[(None, 118.0, None, 0.98), (1.3, 121.0, 1.31, 1.35)])
    >>> len(fig.axes[0].lines) >= 6
    True
    """
    fig, ax = _axes(ax, (7.2, 4.8))
    for k, (name, V, lower, upper, searched) in enumerate(points):
        color = f"C{k % 10}"
        right = upper if upper is not None else searched
        left = lower if lower is not None else right
        ax.plot([left, right], [V, V], color=color, lw=2, alpha=0.7)
        if lower is not None:
            ax.plot([lower], [V], marker="o", color=color, ls="none")
        ax.plot([right], [V], marker="x" if upper is not None else ">", color=color, ls="none",
                markersize=8)
        ax.annotate(name, (right, V), textcoords="offset points",
                    xytext=(6, -3 + 7 * (k % 3 - 1)), fontsize=8)
    if front:
        _draw_front(ax, front)
    ax.axvline(1.0, color="0.4", lw=1, ls="--")
    ax.set_xlabel(f"scale of the {box} box about the nominal (o proven stable, x destabilized, "
                  "> none found up to)", fontsize=8)
    ax.set_ylabel("V (benchmark cost)")
    ax.set_title(f"What robustness costs: V against the robust-stability margin over {box}",
                 fontsize=9)
    ax.grid(True, alpha=0.3)
    return fig


def _draw_front(ax, front) -> None:
    """The tuner's front on the trade-off axes (:func:`plot_trade_off`)."""
    pts = sorted((p for p in front if p[3] is not None), key=lambda p: p[3])
    if not pts:
        return
    ax.plot([p[3] for p in pts], [p[1] for p in pts], color="0.25", ls=":", lw=1.2,
            marker="+", markersize=9, label="tuner's front (found margin; o proven)")
    proven = [p for p in pts if p[2] is not None]
    ax.plot([p[2] for p in proven], [p[1] for p in proven], color="0.25", marker="o",
            markersize=3, ls="none")
    for asked, V, _, upper in pts:
        ax.annotate("no box" if asked is None else f"asked x{asked:g}", (upper, V),
                    textcoords="offset points", xytext=(-4, 6), ha="right", fontsize=7,
                    color="0.25")
    ax.legend(loc="lower right", fontsize=8)
