"""Analysis figures draw exactly what the result objects hold."""
from __future__ import annotations

import math

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from robustdesign.analysis import PlantFamily  # noqa: E402
from robustdesign.analysis.margins import margins  # noqa: E402
from robustdesign.plotting import plot_bode, plot_family_response, plot_nichols  # noqa: E402


@pytest.fixture(scope="module")
def family(bench):
    return PlantFamily.from_benchmark(bench, sets=("nom", "M1"))


@pytest.fixture(scope="module")
def report(pid, family):
    return margins(pid, family.nominal().k1_extremes())


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def test_family_amplitude_curves_like_paper_fig_4_5(family):
    resp = family.k1_extremes().response(np.logspace(0, 3.5, 300))
    fig = plot_family_response(resp)
    lines = fig.axes[0].lines
    assert len(lines) == 2 * 11                               # nom + M1:1..10, two slopes
    mag = resp.magnitude_db()
    for line in lines:
        i = next(j for j, n in enumerate(resp.names)
                 if line.get_label().startswith("Mnom" if resp.models[j] == "nom"
                                                else resp.models[j] + ",")
                 and f"= {resp.k1[j]:.4g}" in line.get_label())
        assert line.get_linestyle() == ("-" if resp.segments[i] == 4 else "--")
        # in Hz like every other frequency plot of the report (was rad/s)
        assert np.allclose(line.get_ydata(), mag[i])
        assert np.allclose(line.get_xdata(), resp.omega / (2 * np.pi))
    assert fig.axes[0].get_xlabel() == "frequency [Hz]"
    # the motor acceleration curve is flat at 1/Jm above the modes (paper, Fig. 4)
    nom_high = resp.names.index(family.nominal()[-1].name)
    assert mag[nom_high, -1] == pytest.approx(-20 * np.log10(5e-3), abs=0.5)


def test_family_plot_options(family):
    resp = family.nominal().response(np.logspace(0, 3, 50))
    assert len(plot_family_response(resp, segments=("high",)).axes[0].lines) == 1
    assert len(plot_family_response(resp, segments=("all",)).axes[0].lines) == 5
    with pytest.raises(ValueError, match="segments"):
        plot_family_response(resp, segments=("mid",))


def test_bode_marks_the_margins(report):
    fig = plot_bode(report)
    ax_m, ax_p = fig.axes
    curves = [ln for ln in ax_m.lines if ln.get_label() in {m.name for m in report.members}]
    assert len(curves) == len(report.members)
    for lm, curve in zip(report.members, curves):
        assert np.allclose(curve.get_ydata(), 20 * np.log10(np.abs(lm.L)))
    marks = [(ln.get_xdata()[0], ln.get_ydata()[0]) for ln in ax_m.lines if ln.get_marker() == "v"]
    want = [(g.omega / (2 * math.pi), -20 * math.log10(g.value)) for lm in report.members
            for g in lm.gain_crossings]
    assert np.allclose(sorted(marks), sorted(want))
    dots = [ln for ln in ax_p.lines if ln.get_marker() == "o"]
    assert len(dots) == sum(len(lm.crossovers) for lm in report.members)


def test_nichols_marks_critical_points_and_crossovers(report):
    fig = report.plot("nichols")
    ax = fig.axes[0]
    crit = [ln.get_xdata()[0] for ln in ax.lines if ln.get_marker() == "x"]
    assert -180 in crit and all((c + 180) % 360 == 0 for c in crit)
    xo = [ln for ln in ax.lines if ln.get_marker() == "o"]
    assert all(ln.get_ydata()[0] == 0 for ln in xo)
    assert len(xo) == sum(len(lm.crossovers) for lm in report.members)
    for lm in report.members:     # each crossover dot sits on the curve at phase PM - 180 + 360 k
        for x in lm.crossovers:
            assert any(abs(((ln.get_xdata()[0] + 180 - x.value) + 180) % 360 - 180) < 1.0
                       for ln in xo)
    with pytest.raises(ValueError, match="unknown kind"):
        report.plot("polar")


def test_plot_selected_members(report):
    name = report.members[0].name
    fig = plot_nichols(report, members=name)
    assert [ln.get_label() for ln in fig.axes[0].lines if not ln.get_label().startswith("_")] \
        == [name]
    with pytest.raises(KeyError, match="no member"):
        plot_bode(report, members="nom / k1=1")


@pytest.fixture(scope="module")
def family_report(pid):
    return margins(pid, PlantFamily.from_benchmark(), check=False)


def test_default_nichols_draws_the_weakest_few_with_a_legend_that_fits(family_report):
    """105 members: the 4 with the smallest disk margin, legend inside the axes, no
    layout warning."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")                 # constrained layout must not warn
        fig = family_report.plot("nichols")
        fig.canvas.draw()
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    weakest = family_report.weakest(4)
    assert labels == [f"{m.name} (disk a {m.disk_alpha:.2f})" for m in weakest]
    assert max(m.disk_alpha for m in weakest) <= min(
        m.disk_alpha for m in family_report.members if m not in weakest)
    box, frame = ax.get_legend().get_window_extent(), ax.get_window_extent()
    assert frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0 <= box.y1 <= frame.y1


def test_default_bode_is_in_hz_and_framed_on_the_useful_range(family_report):
    fig = family_report.plot("bode")
    ax_m, ax_p = fig.axes
    assert ax_p.get_xlabel() == "frequency [Hz]"
    lo, hi = ax_m.get_xlim()
    assert lo == pytest.approx(0.1) and hi == pytest.approx(0.5 / 0.0005)   # Nyquist, Hz
    ylo, yhi = ax_m.get_ylim()
    deepest = min(20 * np.log10(np.abs(m.L)).min() for m in family_report.weakest(4))
    assert ylo > -150 and deepest < ylo                 # the dip near Nyquist is cut off
    # every curve's body (below 80 % of Nyquist) is inside the frame
    for line in ax_m.get_lines()[:4]:
        f, db = line.get_xdata(), line.get_ydata()
        body = db[(f >= 0.1) & (f <= 800)]
        assert np.percentile(body, 1) >= ylo and body.max() <= yhi
