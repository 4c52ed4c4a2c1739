"""Time-domain figures of evaluations and sequences (paper, Fig. 7-9)."""
from __future__ import annotations

from typing import Iterable

import numpy as np

__all__ = ["plot_evaluation", "plot_sequence"]


def _figure(nrows: int, fig=None, height: float = 2.6):
    import matplotlib.pyplot as plt

    if fig is None:
        fig = plt.figure(figsize=(10, height * nrows), layout="constrained")
    axes = fig.subplots(nrows, 1, sharex=True, squeeze=False)[:, 0]
    return fig, axes


def plot_evaluation(ev, models: Iterable[str] = ("nom",), fig=None):
    """Tool position (mm) and motor torque (Nm) over the sequence (paper, Fig. 8-9).

    Parameters
    ----------
    ev : Evaluation
        An evaluation made with ``keep_signals=True``.
    models : iterable of str
        Model names to draw (``"nom"``, ``"M2:1"``, ...), one line each.
    """
    fig, (ax_z, ax_u) = _figure(2, fig)
    for name in models:
        m = ev.models[name]
        if m.result is None:
            raise ValueError("the evaluation kept no signals; use Evaluator(keep_signals=True)")
        t = np.arange(m.result.z.size) * m.result.h
        label = f"{'Mnom' if name == 'nom' else name} ({m.controller})"
        ax_z.plot(t, 1e3 * m.result.z, lw=0.7, label=label)
        ax_u.plot(t, m.result.u, lw=0.7, label=label)
    ax_z.set_ylabel("tool position z [mm]")
    ax_u.set_ylabel("motor torque u [Nm]")
    ax_u.set_xlabel("time [s]")
    ax_z.set_title(f"{ev.c1} / {ev.c2}")
    for ax in (ax_z, ax_u):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    return fig


def plot_sequence(seq, fig=None):
    """Motor and tool torque disturbances of a sequence (paper, Fig. 7)."""
    fig, (ax_w, ax_v) = _figure(2, fig, height=2.0)
    t = seq.time
    ax_w.plot(t, seq.w, lw=0.7, label="w (motor)")
    ax_v.plot(t, seq.v, lw=0.7, color="C1", label="v (tool)")
    ax_w.set_ylabel("w [Nm]")
    ax_v.set_ylabel("v [Nm]")
    ax_v.set_xlabel("time [s]")
    for ax in (ax_w, ax_v):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    return fig
