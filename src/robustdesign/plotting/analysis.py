"""Frequency-domain figures: family amplitude curves, Bode and Nichols of loops.

Everything drawn here was computed by ``robustdesign.analysis``: a
``FamilyResponse`` (``PlantFamily.response()``) or a ``MarginReport``
(``analysis.margins.margins``).  Each function returns the matplotlib figure.
Loop plots are in Hz, like the report's controller plot; without a choice of
members they draw the :data:`DEFAULT_MEMBERS` members with the smallest disk
margins (``MarginReport.weakest``).
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["plot_family_response", "plot_bode", "plot_nichols", "plot_margins",
           "DEFAULT_MEMBERS"]

#: Members drawn by default: the weakest few (a legend of 105 loops is unreadable).
DEFAULT_MEMBERS = 4

#: Lowest frequency of the loop plots (Hz): the integrator's slope below says nothing new.
F_MIN = 0.1

_YLABEL = {"accel": "|qm'' / {i}| [dB re 1 rad/s^2/Nm]", "y": "|qm / {i}| [dB re 1 rad/Nm]",
           "z": "|z / {i}| [dB re 1 m/Nm]"}


def _axes(ax, nrows=1, height=3.2):
    import matplotlib.pyplot as plt

    if ax is not None:
        return ax.figure, ax
    fig = plt.figure(figsize=(8, height * nrows), layout="constrained")
    axes = fig.subplots(nrows, 1, sharex=True, squeeze=False)[:, 0]
    return fig, (axes[0] if nrows == 1 else axes)


def plot_family_response(resp, segments=("low", "high"), ax=None):
    """Amplitude curves of a family: k1_high solid, k1_low dashed (paper, Fig. 4-6).

    The frequency axis is in Hz (``omega / 2 pi``), as in the project's other
    frequency plots (margins, controllers, QFT).

    Parameters
    ----------
    resp : FamilyResponse
        From ``PlantFamily.response()`` (default: motor acceleration over torque).
    segments : iterable of {"low", "high", "all"}
        Which gear segments to draw; intermediate segments (``"all"``) are
        dotted.
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from robustdesign.analysis import PlantFamily
    >>> fig = plot_family_response(PlantFamily.from_benchmark(sets=("nom",)).response())
    >>> sorted(line.get_linestyle() for line in fig.axes[0].lines)  # k1_high, k1_low
    ['-', '--']
    """
    want = set(segments)
    if not want <= {"low", "high", "all"}:
        raise ValueError(f"segments must be among 'low', 'high', 'all', got {segments!r}")
    fig, ax = _axes(ax)
    mag = resp.magnitude_db()
    colors = {}
    for i, name in enumerate(resp.names):
        seg = resp.segments[i]
        high, low = seg == resp.n_segments - 1, seg == 0
        if not (("high" in want and high) or ("low" in want and low) or "all" in want):
            continue
        color = colors.setdefault(resp.models[i], f"C{len(colors) % 10}")
        style = "-" if high else ("--" if low else ":")
        label = f"{'Mnom' if resp.models[i] == 'nom' else resp.models[i]}, " \
                f"{'k1_high' if high else 'k1_low' if low else 'k1'} = {resp.k1[i]:.4g}"
        ax.semilogx(resp.omega / (2 * math.pi), mag[i], style, color=color, lw=0.9,
                    label=label)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(_YLABEL.get(resp.output, "magnitude [dB]").format(i=resp.input))
    ax.grid(True, which="both", alpha=0.3)
    if len(ax.lines) <= 12:
        ax.legend(fontsize=7, loc="best")
    ax.set_title(f"{'sampled' if resp.discrete else 'continuous'} model, "
                 f"{resp.output} over {resp.input}")
    return fig


def _phase_deg(L):
    """Unwrapped phase of L (deg), shifted so that it starts in (-360, 0]."""
    phase = np.degrees(np.unwrap(np.angle(L)))
    return phase - 360.0 * math.ceil(phase[0] / 360.0)


def _members(report, members):
    if members is None:
        return list(report.members) if len(report.members) <= DEFAULT_MEMBERS \
            else report.weakest(DEFAULT_MEMBERS)
    keys = [members] if isinstance(members, (str, tuple)) else list(members)
    return [report[k] for k in keys]


def _label(lm, picked_by_default: bool) -> str:
    return f"{lm.name} (disk a {lm.disk_alpha:.2f})" if picked_by_default else lm.name


def _db_limits(curves, top_fraction: float = 0.8):
    """y-limits (dB) framing the curves below ``top_fraction`` of the Nyquist frequency,
    so that a zero near z = -1 (a dip of hundreds of dB) does not squash the plot."""
    body = [c[f <= top_fraction * f[-1]] for f, c in curves]
    body = np.concatenate([b for b in body if b.size]) if body else np.zeros(1)
    lo, hi = np.percentile(body, 0.5), body.max()
    return 10 * math.floor(lo / 10) - 10, 10 * math.ceil(hi / 10) + 10


def plot_bode(report, members=None, fig=None):
    """Bode diagram of the loops ``L = C G z^-d`` with the margins marked.

    Gain-margin crossings are marked on the magnitude (``-20 log10 k`` at the
    phase crossing), crossovers on the phase (the phase margin to -180 deg).
    Frequencies in Hz from :data:`F_MIN` to Nyquist; the magnitude axis frames
    the curves below 80 % of Nyquist.

    Parameters
    ----------
    report : MarginReport
    members : str, tuple or list, optional
        Member names or ``(model, segment)`` keys (default: the
        :data:`DEFAULT_MEMBERS` with the smallest disk margin).
    fig : matplotlib Figure, optional

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from robustdesign import reference_pid
    >>> from robustdesign.analysis import PlantFamily
    >>> from robustdesign.analysis.margins import margins
    >>> rep = margins(reference_pid(), PlantFamily.from_benchmark(sets=("nom",))[0])
    >>> fig = plot_bode(rep)
    >>> [ax.get_ylabel() for ax in fig.axes]
    ['|L| [dB]', 'arg L [deg]']
    """
    import matplotlib.pyplot as plt

    if fig is None:
        fig = plt.figure(figsize=(8, 6), layout="constrained")
    ax_m, ax_p = fig.subplots(2, 1, sharex=True)
    chosen = _members(report, members)
    curves = []
    for i, lm in enumerate(chosen):
        c = f"C{i % 10}"
        phase = _phase_deg(lm.L)
        f = lm.omega / (2 * math.pi)
        db = 20 * np.log10(np.abs(lm.L))
        curves.append((f, db))
        ax_m.semilogx(f, db, color=c, lw=0.9, label=_label(lm, members is None and len(chosen) < len(report.members)))
        ax_p.semilogx(f, phase, color=c, lw=0.9)
        for g in lm.gain_crossings:
            fg = g.omega / (2 * math.pi)
            ax_m.plot([fg] * 2, [0, -20 * math.log10(g.value)], color=c, lw=1.5)
            ax_m.plot(fg, -20 * math.log10(g.value), "v", color=c, ms=5)
        for x in lm.crossovers:
            p = np.interp(x.omega, lm.omega, phase)
            fx = x.omega / (2 * math.pi)
            ax_p.plot([fx] * 2, [p, p - x.value], color=c, lw=1.5)
            ax_p.plot(fx, p, "o", color=c, ms=4)
    ax_m.axhline(0, color="k", lw=0.6)
    if curves:
        ax_m.set_ylim(*_db_limits(curves))
        ax_m.set_xlim(F_MIN, max(f[-1] for f, _ in curves))
    ax_m.set_ylabel("|L| [dB]")
    ax_p.set_ylabel("arg L [deg]")
    ax_p.set_xlabel("frequency [Hz]")
    lo, hi = ax_p.get_ylim()
    for k in range(math.floor((lo + 180) / 360), math.ceil((hi + 180) / 360) + 1):
        ax_p.axhline(-180 + 360 * k, color="k", lw=0.6, ls=":")
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    ax_m.legend(fontsize=7, loc="lower left")
    ax_m.set_title(f"loop L = C G z^-d of {report.controller!r}"
                   + (f": the {len(chosen)} of {len(report.members)} members with the "
                      "smallest disk margin" if members is None
                      and len(chosen) < len(report.members) else ""))
    return fig


def plot_nichols(report, members=None, ax=None, db_range=(-60.0, 60.0)):
    """Nichols chart (gain in dB over phase) of the loops with the margins marked.

    Critical points ``(-180 + 360 k deg, 0 dB)`` are crosses; gain-margin
    crossings are triangles, crossovers circles.

    Parameters
    ----------
    report : MarginReport
    members : str, tuple or list, optional
        As in :func:`plot_bode` (default: the weakest few members).
    ax : matplotlib Axes, optional
    db_range : (float, float)
        Gain range shown (dB); the curve of an integrating loop runs off to
        large gains at low frequency.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from robustdesign import reference_pid
    >>> from robustdesign.analysis import PlantFamily
    >>> from robustdesign.analysis.margins import margins
    >>> rep = margins(reference_pid(), PlantFamily.from_benchmark(sets=("nom",))[-1])
    >>> plot_nichols(rep).axes[0].get_xlabel()
    'arg L [deg]'
    """
    fig, ax = _axes(ax, height=5.0)
    lo, hi = math.inf, -math.inf
    chosen = _members(report, members)
    for i, lm in enumerate(chosen):
        c = f"C{i % 10}"
        phase = _phase_deg(lm.L)
        mag = 20 * np.log10(np.abs(lm.L))
        ax.plot(phase, mag, color=c, lw=0.9, label=_label(lm, members is None and len(chosen) < len(report.members)))
        for g in lm.gain_crossings:
            ax.plot(np.interp(g.omega, lm.omega, phase), -20 * math.log10(g.value), "v",
                    color=c, ms=6)
        for x in lm.crossovers:
            ax.plot(np.interp(x.omega, lm.omega, phase), 0.0, "o", color=c, ms=5)
        lo, hi = min(lo, phase.min()), max(hi, phase.max())
    for k in range(math.floor((lo + 180) / 360), math.ceil((hi + 180) / 360) + 1):
        ax.plot(-180 + 360 * k, 0, "kx", ms=8, mew=1.5)
    ax.set_ylim(*db_range)
    ax.set_xlabel("arg L [deg]")
    ax.set_ylabel("|L| [dB]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(f"Nichols chart of {report.controller!r}"
                 + (f": the {len(chosen)} of {len(report.members)} members with the smallest "
                    "disk margin" if members is None and len(chosen) < len(report.members)
                    else ""))
    return fig


def plot_margins(report, kind: str = "bode", members=None, fig=None):
    """Dispatch ``MarginReport.plot``: ``kind`` is ``"bode"`` or ``"nichols"``.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from robustdesign import reference_pid
    >>> from robustdesign.analysis import PlantFamily
    >>> from robustdesign.analysis.margins import margins
    >>> rep = margins(reference_pid(), PlantFamily.from_benchmark(sets=("nom",))[0])
    >>> len(rep.plot("nichols").axes)
    1
    """
    if kind == "bode":
        return plot_bode(report, members, fig)
    if kind == "nichols":
        return plot_nichols(report, members, None if fig is None else fig.gca())
    raise ValueError(f"unknown kind {kind!r}; use 'bode' or 'nichols'")
