"""Figures of mu analysis and D-K iteration results (:mod:`robustdesign.design.mu`)."""
from __future__ import annotations

__all__ = ["plot_mu", "plot_dk", "plot_cover", "plot_mu_family"]


def plot_mu(result, fig=None):
    """Mu upper bound over frequency, the lower bound at the peak.

    Parameters
    ----------
    result : MuAnalysis
    fig : matplotlib.figure.Figure, optional

    Examples
    --------
    >>> import control
    >>> from robustdesign.design.mu import Block, mu_analysis
    >>> r = mu_analysis(control.ss([[-1.0]], [[1.0]], [[2.0]], [[0.0]]),
    ...                 [Block.complex()], [0.1, 1.0, 10.0])
    >>> plot_mu(r).axes[0].get_ylabel()
    'mu'
    """
    import matplotlib.pyplot as plt

    if fig is None:
        fig = plt.figure(figsize=(7, 4), layout="constrained")
    ax = fig.subplots()
    ax.semilogx(result.omega, result.upper, lw=1.2, label="upper bound")
    if result.lower == result.lower:
        ax.plot([result.peak_omega], [result.lower], "v", color="C3",
                label=f"lower bound {result.lower:.3g}")
    ax.set_xlabel("omega [rad/s]")
    ax.set_ylabel("mu")
    ax.set_title(f"mu of {result.name}: peak {result.peak:.4g}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def plot_dk(result, fig=None):
    """Mu upper bound of every D-K iteration over frequency.

    Parameters
    ----------
    result : DKResult
    fig : matplotlib.figure.Figure, optional

    Examples
    --------
    >>> from robustdesign.design.mu.dk import _example_result
    >>> plot_dk(_example_result()).axes[0].get_ylabel()
    'mu upper bound'
    """
    import matplotlib.pyplot as plt

    if fig is None:
        fig = plt.figure(figsize=(7, 4), layout="constrained")
    ax = fig.subplots()
    for i, step in enumerate(result.steps, 1):
        ax.semilogx(step.mu.omega, step.mu.upper, lw=1.0,
                    label=f"iteration {i}: {step.mu.peak:.4g}")
    ax.set_xlabel("omega [rad/s]")
    ax.set_ylabel("mu upper bound")
    ax.set_title("D-K iteration")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def plot_cover(cover, fig=None):
    """Relative errors ``l`` of a multiplicative cover and its weight ``|W|`` over frequency.

    Parameters
    ----------
    cover : MultiplicativeCover
    fig : matplotlib.figure.Figure, optional

    Examples
    --------
    >>> from robustdesign.design.mu.cover import _example
    >>> [line.get_label() for line in plot_cover(_example()).axes[0].get_lines()][:2]
    ['relative error l (S&P eq. 7.25)', '|W| (order 1)']
    """
    import matplotlib.pyplot as plt

    if fig is None:
        fig = plt.figure(figsize=(7, 4), layout="constrained")
    ax = fig.subplots()
    ax.loglog(cover.omega, cover.errors, lw=1.0, label="relative error l (S&P eq. 7.25)")
    ax.loglog(cover.omega, cover.magnitude(cover.omega), lw=1.4,
              label=f"|W| (order {cover.order})")
    ax.axvline(cover.binding[1], color="C3", ls=":", lw=1,
               label=f"binding: margin {cover.margin:.3g}")
    ax.set_xlabel("omega [rad/s]")
    ax.set_ylabel("magnitude")
    ax.set_title(f"multiplicative cover of {cover.box}: {cover.n_members} members")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def plot_mu_family(result, fig=None):
    """A mu design over a box of one's own plant: the cover against ``1 / |T|``, and mu.

    Top: the relative errors ``l``, the cover's ``|W|`` and ``1 / |T|`` of the
    nominal loop (robust stability where ``|W| < 1 / |T|``, S&P eq. 7.33);
    bottom: the shipped controller's robust-performance mu upper bound over
    the discrete frequency.

    Parameters
    ----------
    result : MuFamilyResult
    fig : matplotlib.figure.Figure, optional
    """
    import matplotlib.pyplot as plt
    import numpy as np

    if fig is None:
        fig = plt.figure(figsize=(7, 6), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True)
    cover, h = result.cover, result.cover.h
    top.loglog(cover.omega, cover.errors, lw=1.0, label="relative error l")
    top.loglog(cover.omega, cover.magnitude(cover.omega), lw=1.4, label="|W| (cover)")
    top.loglog(cover.omega, 1 / result.t_nominal, lw=1.0, ls="--", label="1 / |T| (nominal)")
    finite = cover.errors[cover.errors > 0]
    top.set_ylim(0.3 * finite.min(), 10 * cover.magnitude(cover.omega).max())
    top.set_ylabel("magnitude")
    top.set_title(f"{result.controller.name}: max |W T| {result.robust_stability_peak:.3g}, "
                  f"mu {result.bound.value:.3g}")
    level = result.level
    bottom.semilogx(2 / h * np.arctan(level.omega * h / 2), level.upper, lw=1.2,
                    label="robust performance mu (upper bound)")
    bottom.axhline(1.0, color="k", lw=0.6)
    bottom.set_xlabel("omega [rad/s]")
    bottom.set_ylabel("mu")
    for ax in (top, bottom):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    return fig
