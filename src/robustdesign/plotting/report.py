"""Comparison figures of the benchmark report (paper, Fig. 8-9 and 11-12).

Each function takes the report's result objects (design entries with their
evaluations, precomputed frequency responses) and returns a figure.
"""
from __future__ import annotations

import numpy as np

__all__ = ["plot_time_responses", "plot_controller_bode", "plot_cost_terms"]


def _fig(nrows: int, ncols: int, width: float = 11.0, height: float = 2.8):
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(width, height * nrows), layout="constrained")
    return fig, fig.subplots(nrows, ncols, squeeze=False)


def plot_time_responses(entries, fig=None):
    """Tool position and torque of every design on Mnom and on its worst model.

    Parameters
    ----------
    entries : list of DesignEntry
        Evaluated with signals kept; ``entry.worst_model`` names the model of
        the right-hand column.
    """
    if fig is None:
        fig, axes = _fig(2, 2)
    else:
        axes = fig.subplots(2, 2, squeeze=False)
    for col, title in enumerate(("Mnom, C1", "worst model of M1/M2, C2")):
        for d in entries:
            model = "nom" if col == 0 else d.worst_model
            res = d.evaluation.models[model].result
            t = np.arange(res.z.size) * res.h
            label = d.name if col == 0 else f"{d.name} ({model})"
            # 94,000 samples a line: rasterized, so that the SVG stays small
            axes[0, col].plot(t, 1e3 * res.z, lw=0.6, label=label, rasterized=True)
            axes[1, col].plot(t, res.u, lw=0.6, label=label, rasterized=True)
        axes[0, col].set_title(title)
        axes[0, col].set_ylabel("tool position z [mm]")
        axes[1, col].set_ylabel("motor torque u [Nm]")
        axes[1, col].set_xlabel("time [s]")
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7)
    return fig


def plot_controller_bode(frequency_hz, responses: dict, fig=None):
    """Amplitude (dB) and phase (deg) of the C2 controllers (paper, Fig. 11-12).

    Parameters
    ----------
    frequency_hz : ndarray
        Frequencies in Hz.
    responses : dict
        Design name -> complex response of its C2 on ``frequency_hz``.
    """
    if fig is None:
        fig, axes = _fig(2, 1, width=9.0)
    else:
        axes = fig.subplots(2, 1, squeeze=False)
    ax_m, ax_p = axes[0, 0], axes[1, 0]
    for name, r in responses.items():
        ax_m.semilogx(frequency_hz, 20 * np.log10(np.abs(r)), label=name)
        ax_p.semilogx(frequency_hz, np.degrees(np.unwrap(np.angle(r))), label=name)
    # a Tustin zero at z = -1 sends the magnitude to -inf at Nyquist: frame the
    # curves below 80 % of it
    body = frequency_hz <= 0.8 * frequency_hz[-1]
    if responses and body.any():
        db = np.concatenate([20 * np.log10(np.abs(r[body])) for r in responses.values()])
        ax_m.set_ylim(np.floor(db.min() / 10) * 10 - 10, np.ceil(db.max() / 10) * 10 + 10)
    ax_m.set_ylabel("magnitude [dB]")
    ax_p.set_ylabel("phase [deg]")
    ax_p.set_xlabel("frequency [Hz]")
    ax_m.set_title("controllers C2")
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    return fig


def plot_cost_terms(entries, reference: dict, fig=None):
    """Each term ``e_i / r_i`` of V_nom (C1 on Mnom) per design.

    ``reference`` holds the ``r_i`` of the definition (the reference PID's
    metrics), so a bar of height 1 is the PID's value; V_nom is ``gamma``
    times the sum of the ratios (paper, eq. 17).
    """
    if fig is None:
        fig, axes = _fig(1, 1, width=11.0, height=3.6)
    else:
        axes = fig.subplots(1, 1, squeeze=False)
    ax = axes[0, 0]
    names = list(reference)
    width = 0.8 / len(entries)
    x = np.arange(len(names))
    for i, d in enumerate(entries):
        m = d.evaluation.nom.metrics
        ratio = [np.nan if m is None else m[k] / reference[k] for k in names]
        ax.bar(x + (i - (len(entries) - 1) / 2) * width, ratio, width, label=d.name)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xticks(x, names)
    ax.set_ylabel("metric / reference PID [-]")
    ax.set_title("cost terms of V_nom relative to the reference PID")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8, ncols=min(len(entries), 4))
    return fig
