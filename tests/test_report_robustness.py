"""The report's section "Robustness over the boxes", checked by independent means.

The verdicts of the table are re-derived from the closed-loop poles of the
worst points it names (``evaluation.checks.linearized_radii`` on a plant built
by ``Plant.from_factors``, a path independent of the box search's batched
loops), and the page is checked to show every design and box.
"""
from __future__ import annotations

import shutil
from pathlib import Path

import pytest

import robustdesign as rd
from robustdesign.evaluation.checks import linearized_radii
from robustdesign.plant import Plant
from robustdesign.report import BoxSettings, box_robustness, collect, robustness_section
from robustdesign.report.cache import BoxCache
from robustdesign.report.html import write_report
from robustdesign.report.robustness import robustness_figure

SHIPPED = Path(__file__).resolve().parent.parent / "designs" / "controllers"
SMALL = BoxSettings(samples=64, runs=1, max_corners=0, certify=False, margins=False,
                    local_starts=1, local_iterations=1)


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """overfit (the tuned C2 shipped before the box requirement: unstable inside M2, stable on its
    listed models), qft, and a zero C2."""
    d = tmp_path_factory.mktemp("robust") / "controllers"
    d.mkdir()
    for c in ("C1", "C2"):
        shutil.copy(SHIPPED / f"qft_{c}.json", d / f"qft_{c}.json")
    shutil.copy(SHIPPED / "tuned_C1.json", d / "overfit_C1.json")
    shutil.copy(SHIPPED.parents[1] / "tests" / "data" / "overfit_tuned_C2.json",
                d / "overfit_C2.json")
    pid = rd.reference_pid()
    pid.save(d / "zero_C1.json")
    rd.DiscreteController.from_tf([0.0], [1.0], pid.dt, "zero").save(d / "zero_C2.json")
    data = collect(d, cache=BoxCache())                  # the run's cache (conftest)
    return data, box_robustness(data, SMALL, cache=BoxCache())


def _radius(bench, ctrl, factors, k1):
    plant = Plant.from_factors(bench, "check", factors)
    k, r = min(linearized_radii(plant, ctrl, bench.h), key=lambda kr: abs(kr[0] - k1))
    assert k == pytest.approx(k1, rel=1e-12)
    return r


def test_every_design_and_box_has_a_row(results):
    data, res = results
    assert [(r.design, r.box) for r in res] == [
        (d.name, s) for d in data.designs for s in data.bench.uncertainty]


def test_found_instability_is_confirmed_by_closed_loop_poles(results):
    data, res = results
    bench = data.bench
    tuned = next(r for r in res if r.design == "overfit" and r.box == "M2")
    w = tuned.linear.worst["radius"]
    assert not tuned.holds and w.value >= 1.0
    # the same point, rebuilt from its factors, through the evaluator's own check
    assert _radius(bench, tuned.linear.loop.ctrl, w.factors, w.k1) == pytest.approx(w.value,
                                                                                   abs=1e-9)
    tuned_ev = next(d for d in data.designs if d.name == "overfit").evaluation
    assert all(m.stable for k, m in tuned_ev.models.items() if k.startswith("M2"))


def test_worst_radius_of_a_holding_design_is_a_true_maximum_of_its_samples(results):
    data, res = results
    qft = next(r for r in res if r.design == "qft" and r.box == "M2")
    w = qft.linear.worst["radius"]
    box = qft.linear.loop.box
    # independent: seeded uniform points, each through the evaluator's check
    for point in box.sample(6, seed=11, method="uniform"):
        factors = box.factors(point)
        for k1, r in linearized_radii(Plant.from_factors(data.bench, "p", factors),
                                      qft.linear.loop.ctrl, data.bench.h):
            assert r <= w.value + 1e-12
    assert w.value < 1.0


def test_an_unanalysable_design_is_a_row_not_a_crash(results, tmp_path):
    data, res = results
    zero = [r for r in res if r.design == "zero"]
    section = robustness_section(res, SMALL, [robustness_figure(res)])
    index = write_report(data, {}, tmp_path, [section], box=res)
    page = index.read_text()
    # Table 3 says per design whether its C2 holds on each box, as the section found
    assert "holds on the M1 box" in page and "holds on the M2 box" in page
    import json
    box = json.loads((tmp_path / "results.json").read_text())["box"]
    assert box["overfit"]["M2"]["holds"] is False and box["overfit"]["M2"]["worst_radius"] > 1
    assert box["qft"]["M2"]["holds"] is True and box["zero"]["M2"]["holds"] is False
    assert "Robustness over the boxes" in page and (tmp_path / "robustness_map.png").is_file()
    for r in res:
        assert r.design in page
    # the zero C2 leaves the rigid-body pole at z = 1: not stable, whichever way it is said
    assert all(not r.holds for r in zero)
    assert page.count("<tr>") >= len(res)


@pytest.mark.parametrize("starts, iterations", [(1, 1), (2, 2), (0, 3)])
def test_local_search_settings_set_the_number_of_nonlinear_runs(starts, iterations):
    """``local_starts`` compass searches of ``local_iterations`` rounds of ``2 n`` points:
    the run count is nominal + linear worst points + samples + that, counted by hand
    on a one-parameter box (n = 1)."""
    from robustdesign.analysis.uncertainty import UncertaintyBox
    from robustdesign.evaluation.boxcheck import check_box

    box = UncertaintyBox.from_ranges({"k1": 0.1}, name="M1")
    s = BoxSettings(samples=2, runs=3, max_corners=0, certify=False, margins=False,
                    local_starts=starts, local_iterations=iterations)
    res = check_box(rd.reference_pid(), box, settings=s)
    linear_worst = len(res.linear.worst)
    assert res.nonlinear.runs == 1 + linear_worst + 3 + starts * iterations * 2


@pytest.mark.parametrize("field", ["local_starts", "local_iterations"])
def test_negative_local_search_settings_are_refused(field):
    with pytest.raises(ValueError, match="local_starts and local_iterations must be >= 0"):
        BoxSettings(**{field: -1})
