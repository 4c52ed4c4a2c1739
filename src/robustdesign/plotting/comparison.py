"""Comparison figures of the benchmark report (paper, Fig. 8-9 and 11-12).

Each function takes the report's result objects (design entries with their
evaluations, precomputed frequency responses) and returns a figure.
"""
from __future__ import annotations

import numpy as np

__all__ = ["plot_time_responses", "plot_controller_bode", "plot_cost_terms", "m4_points"]


def _fig(nrows: int, ncols: int, width: float = 11.0, height: float = 2.8):
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(width, height * nrows), layout="constrained")
    return fig, fig.subplots(nrows, ncols, squeeze=False)


#: Columns of the time-response figure: (model key or None for the worst, signal).
_TIME_COLUMNS = (("nom", "z"), ("nom", "u"), (None, "z"), (None, "u"))


def m4_points(t: np.ndarray, y: np.ndarray, bins: int = 2000) -> tuple[np.ndarray, np.ndarray]:
    """The samples a line plot of ``(t, y)`` needs at up to ``bins`` pixel columns.

    M4 aggregation (Jugel, Jerzak, Hackenbroich & Markl, "M4: a
    visualization-oriented time series data aggregation", PVLDB 7(10), 2014):
    in each of ``bins`` equal runs of samples the first, the last, the
    smallest and the largest are kept, in time order.  Drawn on columns of
    pixels that hold whole runs, the polyline through them covers the same
    pixels as the one through every sample; with the default 2000 runs over a
    panel some 250 px wide, a run straddles two columns at most, and every
    kept point is a sample.

    Examples
    --------
    >>> t = np.arange(10.0)
    >>> tt, yy = m4_points(t, np.array([0, 5, 1, 2, -3, 4, 0, 0, 9, 1.0]), bins=2)
    >>> tt.tolist(), yy.tolist()
    ([0.0, 1.0, 4.0, 5.0, 6.0, 8.0, 9.0], [0.0, 5.0, -3.0, 4.0, 0.0, 9.0, 1.0])
    """
    n = y.size
    k = -(-n // bins)                       # samples a run
    if n <= 4 * bins or k < 2:
        return t, y
    starts = np.arange(0, n, k)
    ends = np.minimum(starts + k, n) - 1
    pad = np.pad(y, (0, starts.size * k - n), mode="edge").reshape(starts.size, k)
    lo = starts + np.argmin(pad, axis=1)
    hi = starts + np.argmax(pad, axis=1)
    keep = np.unique(np.concatenate([starts, ends, np.minimum(lo, ends), np.minimum(hi, ends)]))
    return t[keep], y[keep]


def plot_time_responses(entries, fig=None):
    """Tool position and torque of every design, small multiples (paper, Fig. 8-9).

    One row per design, four columns: z and u on Mnom with C1, z and u on
    the design's worst model with C2; every column shares its y-axis, so the
    rows compare at a glance, and each panel names its design and model (no
    legend over the traces).

    Parameters
    ----------
    entries : list of DesignEntry
        Evaluated with signals kept; ``entry.worst_model`` names the model of
        the right-hand columns.
    """
    import matplotlib.pyplot as plt

    n = max(len(entries), 1)
    if fig is None:
        fig = plt.figure(figsize=(11.0, 1.25 * n + 0.9), layout="constrained")
    axes = fig.subplots(n, 4, sharex=True, sharey="col", squeeze=False)
    for row, d in enumerate(entries):
        for col, (model, signal) in enumerate(_TIME_COLUMNS):
            ax = axes[row, col]
            key = model or d.worst_model
            res = d.evaluation.models[key].result
            t = np.arange(res.z.size) * res.h
            y = 1e3 * res.z if signal == "z" else res.u
            # 94,000 samples a line, a panel 250 px wide: the M4 points draw the same
            # pixels; rasterized, so that the SVG stays small
            ax.plot(*m4_points(t, y), lw=0.5, color="C0" if signal == "z" else "C1",
                    rasterized=True, label=f"{d.name}, {'Mnom' if key == 'nom' else key}")
            ax.text(0.01, 0.95, f"{d.name}: {'Mnom, C1' if key == 'nom' else key + ', C2'}",
                    transform=ax.transAxes, fontsize=8, va="top",
                    bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none",
                          "alpha": 0.8})
            ax.grid(True, alpha=0.3)
            ax.tick_params(labelsize=8)
    titles = ("tool position, Mnom (C1)", "motor torque, Mnom (C1)",
              "tool position, worst model (C2)", "motor torque, worst model (C2)")
    for col, title in enumerate(titles):
        axes[0, col].set_title(title, fontsize=9)
        axes[-1, col].set_xlabel("time [s]", fontsize=9)
    for row in range(n):
        axes[row, 0].set_ylabel("z [mm]", fontsize=8)
        axes[row, 1].set_ylabel("u [Nm]", fontsize=8)
        axes[row, 2].set_ylabel("z [mm]", fontsize=8)
        axes[row, 3].set_ylabel("u [Nm]", fontsize=8)
    return fig


def _phase(r) -> np.ndarray:
    """Phase (deg) in (-180, 180], the curve broken (NaN) where it wraps.

    The unwrapped phase of a controller with lightly damped zeros winds a
    whole turn up (the shipped loopshape C2 reached +421 deg); drawn on one
    turn it reads as the controller's phase everywhere.

    Examples
    --------
    >>> _phase(np.exp(1j * np.radians([60.0, 170.0, 190.0, 200.0]))).round(6).tolist()
    [60.0, 170.0, nan, -160.0]
    """
    p = -np.degrees(np.angle(np.conj(np.asarray(r, dtype=complex))))   # (-180, 180]
    p = np.where(p <= -180.0, p + 360.0, p)
    out = p.copy()
    out[1:][np.abs(np.diff(p)) > 180.0] = np.nan
    return out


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
    mags = {}
    for name, r in responses.items():
        with np.errstate(divide="ignore"):        # a zero controller: -inf dB, not drawn
            mags[name] = 20 * np.log10(np.abs(r))
        ax_m.semilogx(frequency_hz, mags[name], label=name)
        ax_p.semilogx(frequency_hz, _phase(r), label=name)
    # a Tustin zero at z = -1 sends the magnitude to -inf at Nyquist: frame the
    # curves below 80 % of it
    body = frequency_hz <= 0.8 * frequency_hz[-1]
    db = np.concatenate([m[body] for m in mags.values()]) if mags else np.zeros(0)
    db = db[np.isfinite(db)]
    if db.size:
        ax_m.set_ylim(np.floor(db.min() / 10) * 10 - 10, np.ceil(db.max() / 10) * 10 + 10)
    ax_m.set_ylabel("magnitude [dB]")
    ax_p.set_ylabel("phase [deg]")
    ax_p.set_ylim(-180, 180)
    ax_p.set_yticks(range(-180, 181, 90))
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
