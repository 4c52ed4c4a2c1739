"""Figures read as they should: the controllers' Bode phase starts in
(-180, 180] deg (no curve at +420 deg) and is the controller's phase modulo a turn;
the report's frequency axes are all in Hz.
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from robustdesign import load_controller  # noqa: E402
from robustdesign.plotting.comparison import plot_controller_bode  # noqa: E402


@pytest.mark.parametrize("name", ["hinf", "loopshape", "mu", "qft", "sliding", "tuned",
                                  "lmi", "polished"])
def test_controller_phase_starts_in_one_turn_and_is_the_controllers(name):
    c = load_controller(f"designs/controllers/{name}_C2.json")
    f = np.logspace(-1, np.log10(0.5 / c.dt), 400)
    r = c.freqresp(2 * np.pi * f)
    fig = plot_controller_bode(f, {name: r})
    phase = fig.axes[1].get_lines()[0].get_ydata()
    drawn = np.isfinite(phase)
    assert drawn.sum() >= len(f) - 4 and np.all((phase[drawn] > -180) & (phase[drawn] <= 180))
    # the drawn curve is the controller's phase modulo a turn (python's cmath angle)
    turns = (phase[drawn] - np.degrees(np.angle(r[drawn]))) / 360
    assert np.allclose(turns, np.round(turns), atol=1e-9)


def test_a_phase_a_turn_up_is_drawn_a_turn_down():
    f = np.array([1.0, 2.0, 3.0, 4.0])
    r = np.exp(1j * np.radians([420.0, 530.0, 550.0, 560.0]))
    fig = plot_controller_bode(f, {"x": r})
    y = fig.axes[1].get_lines()[0].get_ydata()
    assert y[:2] == pytest.approx([60.0, 170.0]) and np.isnan(y[2]) and y[3] == pytest.approx(-160.0)


def test_family_and_controller_figures_share_the_hz_axis():
    from robustdesign.analysis import PlantFamily
    from robustdesign.plotting.analysis import plot_family_response

    fig = plot_family_response(PlantFamily.from_benchmark(sets=("nom",)).response())
    assert fig.axes[0].get_xlabel() == "frequency [Hz]"
    c = load_controller("designs/controllers/hinf_C2.json")
    f = np.logspace(0, 2, 10)
    assert plot_controller_bode(f, {"c": c.freqresp(2 * np.pi * f)}).axes[1].get_xlabel() \
        == "frequency [Hz]"


def test_m4_points_keep_every_runs_extremes_of_a_noisy_torque():
    """The time-response panels draw ``m4_points``: on the reference PID's motor torque
    over M2:1 (94,000 noisy samples) every run of samples keeps its first, last, smallest
    and largest sample, so every run's range and the whole range are the signal's."""
    from robustdesign import load_benchmark, reference_pid
    from robustdesign.evaluation import Evaluator
    from robustdesign.plotting.comparison import m4_points

    bench = load_benchmark()
    res = Evaluator(bench, keep_signals=True).evaluate(reference_pid(bench)).models["M2:1"].result
    t, y = np.arange(res.u.size) * res.h, res.u
    tt, yy = m4_points(t, y)
    assert 4000 < tt.size <= 8000 and np.all(np.diff(tt) > 0)
    assert set(tt.tolist()) <= set(t.tolist())                  # every point a sample
    assert np.array_equal(yy, y[np.searchsorted(t, tt)])
    k = -(-y.size // 2000)
    for i in range(0, y.size, k):
        run = (tt >= t[i]) & (tt <= t[min(i + k, y.size) - 1])
        assert yy[run].min() == y[i:i + k].min() and yy[run].max() == y[i:i + k].max()
        assert tt[run][0] == t[i] and tt[run][-1] == t[min(i + k, y.size) - 1]


def _three_figures():
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter

    figs = {}
    for k, n in (("one", 1), ("four", 4), ("two", 2)):
        fig = plt.figure(figsize=(4, 3))
        for i, ax in enumerate(fig.subplots(1, n, squeeze=False).flat):
            ax.plot(np.arange(50.0), np.sin(np.arange(50.0) * (i + 1)))
        figs[k] = (fig, f"caption {k}")
    fig = plt.figure(figsize=(4, 3))               # a local function: it does not pickle
    ax = fig.subplots()
    ax.plot([0, 1], [1, 0])
    ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _: f"<{x:g}>"))
    figs["local"] = (fig, "caption local")
    return figs


def test_a_figure_helper_process_writes_the_same_files(tmp_path):
    """Half of the figures written by a second process: the same PNG and SVG bytes as
    all of them written here, the same captions; an unpicklable figure is written here."""
    from robustdesign.report.html import _shares, figure_helper, save_figures

    here = save_figures(_three_figures(), tmp_path / "here")
    helper = figure_helper()
    try:
        figs = _three_figures()
        stems_there = {s for s, _, _ in _shares([(s, f) for s, (f, _) in figs.items()])[1]}
        there = save_figures(figs, tmp_path / "there", helper)
    finally:
        helper.shutdown()
    assert here == there and list(here) == ["one", "four", "two", "local"]
    assert stems_there and "local" not in stems_there
    for stem in here:
        for ext in ("png", "svg"):
            a = (tmp_path / "here" / f"{stem}.{ext}").read_bytes()
            assert a == (tmp_path / "there" / f"{stem}.{ext}").read_bytes(), (stem, ext)


def test_a_failed_figure_helper_leaves_its_figures_to_this_process(tmp_path):
    """A helper whose job fails (a dead process, an error there) costs nothing but time:
    every figure is still written, the same bytes as without a helper."""
    from concurrent.futures import Future

    from robustdesign.report.html import save_figures

    class Failing:
        def submit(self, *args):
            f = Future()
            f.set_exception(OSError("helper gone"))
            return f

    save_figures(_three_figures(), tmp_path / "here")
    save_figures(_three_figures(), tmp_path / "there", Failing())
    for stem in ("one", "four", "two", "local"):
        for ext in ("png", "svg"):
            assert ((tmp_path / "here" / f"{stem}.{ext}").read_bytes()
                    == (tmp_path / "there" / f"{stem}.{ext}").read_bytes()), (stem, ext)
