"""The tuner's front (``designs/front``): what each robust stability margin on M2 costs.

Every point is checked by other paths than the tuner's own: its V and its
verdicts by the evaluator, the margin it was asked for by closed-loop poles
on the corners of the weakly damped half of the grown box (each loop built
from ``Plant.linear``, as in ``test_box_tuned``), and its found margin by the
poles at the destabilizing point the analysis names, which must lie on the
box grown by that margin.
"""
from __future__ import annotations

import json
import math
import runpy
import types
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import robustdesign as rd  # noqa: E402
from robustdesign.analysis.box_certificate import load_certificate  # noqa: E402
from robustdesign.analysis.uncertainty import UncertaintyBox  # noqa: E402
from robustdesign.evaluation import Evaluator  # noqa: E402
from robustdesign.plotting.robust import plot_trade_off  # noqa: E402
from robustdesign.report.robustness import load_front, trade_off_figure  # noqa: E402

from test_box_tuned import weakly_damped_corners  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
CONTROLLERS = ROOT / "designs" / "controllers"
ROWS = load_front(CONTROLLERS)
SPECS = runpy.run_path(str(ROOT / "designs" / "specs" / "front.py"))
C1 = rd.load_controller(CONTROLLERS / "polished_C1.json")
#: V and the C2 cost as front.json has them, against a fresh evaluation (other machines'
#: BLAS kernels move V by about 1e-12; README, "Reproducible").
V_RTOL = 1e-9
#: The destabilizing point's spectral radius: on the unit circle to this.
CRITICAL_TOL = 1e-7


def _id(row) -> str:
    return "none" if row["margin_asked"] is None else f"x{row['margin_asked']:g}"


def test_the_front_has_every_margin_of_its_specs_and_the_shipped_pair():
    asked = [r["margin_asked"] for r in ROWS]
    assert asked == [None] + sorted(set(m for m in SPECS["MARGINS"] if m is not None) | {1.1})
    shipped = next(r for r in ROWS if r["margin_asked"] == 1.1)
    assert shipped["file"] == "designs/controllers/polished_C2.json"


@pytest.mark.parametrize("row", ROWS, ids=_id)
def test_each_point_scores_its_v_and_meets_the_requirements(row, bench):
    ev = Evaluator(bench, keep_signals=False).evaluate(C1, rd.load_controller(ROOT / row["file"]))
    assert ev.met, ev.failures
    assert row["met"] is True
    assert math.isclose(ev.V, row["V"], rel_tol=V_RTOL)
    c2 = bench.cost.beta_1 * ev.sets["M1"].V + bench.cost.beta_2 * ev.sets["M2"].V
    assert math.isclose(c2, row["C2_cost"], rel_tol=V_RTOL)


def _radius(ctrl, members) -> float:
    return max(float(np.abs(m.closed_loop_poles(ctrl)).max()) for m in members)


@pytest.mark.parametrize("row", [r for r in ROWS if r["margin_asked"] is not None], ids=_id)
def test_each_point_is_stable_on_the_box_grown_by_its_margin(row, bench):
    ctrl = rd.load_controller(ROOT / row["file"])
    grown = UncertaintyBox.from_benchmark(bench, "M2").scaled(row["margin_asked"])
    worst = max(_radius(ctrl, grown.members(t)) for t in weakly_damped_corners(grown))
    assert worst < 1.0
    assert row["margin_upper"] is None or row["margin_upper"] > row["margin_asked"]


@pytest.mark.parametrize("row", [r for r in ROWS if r["margin_upper"] is not None], ids=_id)
def test_each_found_margin_is_an_unstable_point_on_the_grown_box(row, bench):
    """The named point lies on the box grown by ``margin_upper``, and its loop has a
    pole on the unit circle (poles of ``Plant.linear``'s loops, every gear slope)."""
    ctrl = rd.load_controller(ROOT / row["file"])
    m2 = UncertaintyBox.from_benchmark(bench, "M2")
    t = np.asarray(row["critical_point"])
    assert np.max(np.abs(t)) == pytest.approx(row["margin_upper"], rel=1e-9)
    assert _radius(ctrl, m2.members(t)) == pytest.approx(1.0, abs=CRITICAL_TOL)
    if row["margin_lower"] is not None:
        assert row["margin_lower"] <= row["margin_upper"]


def test_more_margin_costs_more(bench):
    """The front's shape, on the values just re-evaluated above: V grows with the margin
    asked, and the point without a box requirement is the cheapest."""
    Vs = [r["V"] for r in ROWS]
    assert Vs == sorted(Vs)


def test_the_trade_off_figure_draws_the_front(tmp_path):
    """``trade_off_figure`` finds ``front/front.json`` beside the designs' folder and
    draws its points at their found margins and V, and names them in the caption."""
    (tmp_path / "controllers").mkdir()
    (tmp_path / "front").mkdir()
    (tmp_path / "front" / "front.json").write_text(json.dumps(ROWS))
    lin = types.SimpleNamespace(margin_lower=1.12, margin_upper=1.165, searched_scale=2.0)
    box = [types.SimpleNamespace(design="polished", box="M2", error=None, linear=lin)]
    data = types.SimpleNamespace(designs_dir=str(tmp_path / "controllers"), designs=[
        types.SimpleNamespace(name="polished", evaluation=types.SimpleNamespace(V=118.9))])
    stem, fig, caption = trade_off_figure(data, box)
    front = next(ln for ln in fig.axes[0].lines if ln.get_linestyle() == ":")
    drawn = sorted((r for r in ROWS if r["margin_upper"] is not None),
                   key=lambda r: r["margin_upper"])
    assert list(front.get_xdata()) == [r["margin_upper"] for r in drawn]
    assert list(front.get_ydata()) == [r["V"] for r in drawn]
    assert "tuner's front" in caption
    assert all(f"V {r['V']:.1f}" in caption for r in ROWS)


def test_a_malformed_front_is_refused_by_name(tmp_path):
    (tmp_path / "front").mkdir()
    path = tmp_path / "front" / "front.json"
    path.write_text(json.dumps([{"margin_asked": 1.3, "V": float("nan"),
                                 "margin_lower": None, "margin_upper": 1.4}]))
    with pytest.raises(ValueError, match=r"front\.json: point 0 has a value"):
        load_front(tmp_path / "controllers")
    path.write_text("{")
    with pytest.raises(ValueError, match="not JSON"):
        load_front(tmp_path / "controllers")
    assert load_front(tmp_path / "elsewhere" / "controllers") == []


def test_plot_without_a_front_draws_no_front():
    fig = plot_trade_off([("a", 130.0, 1.1, 1.3, 2.0)])
    assert not [ln for ln in fig.axes[0].lines if ln.get_linestyle() == ":"]


@pytest.mark.parametrize("row", [r for r in ROWS if r["certificate"]], ids=_id)
def test_each_proven_margin_is_a_certificate_that_checks(row, bench):
    """The proven margin is a zero-exclusion certificate of M2 grown that far, checked here
    item by item against the point's controller, and below the found one."""
    ctrl = rd.load_controller(ROOT / row["file"])
    cert = load_certificate(ROOT / row["certificate"])
    check = cert.check(ctrl, UncertaintyBox.from_benchmark(bench, "M2"))
    assert check.ok, check.reason
    assert cert.scale == pytest.approx(row["margin_lower"])
    assert cert.scale < row["margin_upper"]


def test_the_readme_table_is_front_json():
    lines = (ROOT / "README.md").read_text().splitlines()
    head = lines.index("| margin asked on M2 | V | V1 + 0.3 V2 | M2 margin: proven / found "
                       "| controller |")
    table = lines[head + 2:head + 2 + len(ROWS)]
    assert not lines[head + 2 + len(ROWS)].startswith("|")
    for line, r in zip(table, ROWS):
        asked = ("none (the listed models only)" if r["margin_asked"] is None
                 else f"x{r['margin_asked']:g}")
        proven = "-" if r["margin_lower"] is None else f"{r['margin_lower']:.3f}"
        assert line == (f"| {asked} | {r['V']:.1f} | {r['C2_cost']:.2f} | {proven} / "
                        f"{r['margin_upper']:.3f} | `{r['file']}` |")
