"""Robust tuning for the boxes: box scenarios in the objective, adversarial rounds.

The references are independent of the tuner: closed-loop poles of the sampled
loop built by :class:`~robustdesign.analysis.family.FamilyMember` for the
scenario radii, the Evaluator's own metrics for the scenario violations, a
fresh :func:`~robustdesign.evaluation.boxcheck.check_box` and a dense grid of
closed-loop poles over the box for the robust result.
"""
from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from robustdesign import load_benchmark, reference_pid
from robustdesign.analysis.family import FamilyMember
from robustdesign.analysis.uncertainty import UncertaintyBox
from robustdesign.design.result import DesignError
from robustdesign.design.structures import pid_structure
from robustdesign.design.tune import (RobustTuneResult, Scenario, TuningObjective, restart,
                                      tune_robust)
from robustdesign.evaluation.boxcheck import BoxSettings, check_box
from robustdesign.evaluation.worstcase import evaluate_model

BENCH = load_benchmark()
REF = BENCH.reference_controller
#: settling limits relaxed so that the reference PID meets them: the test is about
#: the box's stability margin, which a few CMA-ES steps can change
RELAXED = dataclasses.replace(BENCH, requirements=dataclasses.replace(
    BENCH.requirements, settle_max_nom_M1=30.0, settle_max_M2=30.0))
RANGES = {"k1": (1.0, 1.3), "d1": (0.5, 1.0), "d2": (0.5, 1.0), "d3": (0.5, 1.0)}
SETTINGS = BoxSettings(samples=16, runs=1, max_corners=16, certify=False, margins=False,
                       radius_limit=0.99975, ratio_limit=1.0)


def _radius(ctrl, plant) -> float:
    """Largest closed-loop pole modulus over the gear slopes, built independently."""
    slopes = plant.gear.slopes
    return max(float(np.abs(FamilyMember.from_plant(plant.name, plant.linear(k), i, BENCH.h,
                                                    BENCH.control.delay_samples, len(slopes))
                            .closed_loop_poles(ctrl)).max()) for i, k in enumerate(slopes))


def test_scenario_validates_and_builds_the_scaled_plant():
    s = Scenario.from_factors("M2 box 1", "M2", {"k1": 1.3, "Jm": 0.9})
    nominal = Scenario.from_factors("n", "M1", {}).plant()
    p = s.plant()
    assert p.gear.k1_high == pytest.approx(1.3 * nominal.gear.k1_high)
    assert p.params.Jm == pytest.approx(0.9 * nominal.params.Jm)
    with pytest.raises(ValueError, match="unknown factor"):
        Scenario.from_factors("x", "M2", {"kk": 1.0})
    with pytest.raises(ValueError, match="'M1' or 'M2'"):
        Scenario.from_factors("x", "nom", {})
    with pytest.raises(ValueError, match="C2 only"):
        TuningObjective(pid_structure(), "C1", scenarios=[s])
    with pytest.raises(ValueError, match="unique"):
        TuningObjective(pid_structure(), "C2", scenarios=[s, s])


def test_scenarios_constrain_but_do_not_cost():
    """A scenario adds its run's violations (by its set's rule, as evaluate_model judges
    it) and its radius margin, never cost; its radius is the independent poles'."""
    s = pid_structure(REF.Kp, REF.Ki, REF.Kd, REF.Tf)
    sc = Scenario.from_factors("M2 box 1", "M2", {"k1": 1.3, "d1": 0.5, "d2": 0.5, "d3": 0.5})
    plain = TuningObjective(s, "C2")(s.x0)
    obj = TuningObjective(s, "C2", scenarios=[sc])
    with_sc = obj(s.x0)
    assert with_sc.cost == plain.cost and with_sc.sets == plain.sets
    assert with_sc.runs == plain.runs + 1
    verdict = evaluate_model(reference_pid(), dict(sc.factors), set="M2")
    limit = BENCH.requirements.settle_max_M2
    expected = sum(max(0.0, verdict.metrics[t] / limit - 1) for t in ("Ts1", "Ts2", "Ts3", "Ts4"))
    expected += max(0.0, verdict.metrics["TNOISE"] / BENCH.requirements.tnoise_max - 1)
    assert with_sc.violation - plain.violation == pytest.approx(expected, rel=1e-9, abs=1e-12)
    r = _radius(obj.controller(s.x0), sc.plant())
    assert obj.scenario_radii(obj.controller(s.x0)) == [pytest.approx(r, abs=1e-12)]
    lim = r - 1e-5
    tight = TuningObjective(s, "C2", scenarios=[sc], radius_limit=lim)(s.x0)
    assert tight.violation - with_sc.violation == pytest.approx((r - lim) / (1 - lim), rel=1e-6)


def _robust(seed=3):
    box = UncertaintyBox.from_ranges(RANGES, RELAXED, name="M2")
    start = pid_structure(REF.Kp, REF.Ki, REF.Kd, REF.Tf)
    return box, tune_robust(start, RELAXED, rounds=3, settings=SETTINGS, add=2, boxes=[box],
                            seed=seed, budget=12, popsize=6, sigma0=0.1, backend="serial",
                            callback=None)


@pytest.fixture(scope="module")
def robust():
    return _robust()


def test_robust_tuning_result_holds_on_an_independent_check(robust):
    box, res = robust
    assert isinstance(res, RobustTuneResult)
    assert len(res.rounds) >= 2 and res.rounds[0].added       # the box search added points
    assert len(res.scenarios) == sum(len(r.added) for r in res.rounds[:-1])
    assert res.rounds[-1].holds and not res.rounds[0].holds
    # its own final check, re-run independently: the same verdict within the margins
    again = check_box(res.controller, box, "M2", SETTINGS)
    assert again.within and again.worst_radius < SETTINGS.radius_limit
    # and a dense grid of closed-loop poles over the box's four factors (5^4 points)
    grid = np.linspace(-1.0, 1.0, 5)
    worst = max(_radius(res.controller, box.plant(np.array(p)))
                for p in itertools.product(grid, repeat=box.dim))
    assert worst < 1.0
    # every scenario's loop is stable (the result's verify, and poles built here)
    assert all(_radius(res.controller, sc.plant(RELAXED)) < 1 for sc in res.scenarios)
    assert res.verify(()).ok


def test_robust_tuning_rounds_are_deterministic(robust):
    _, a = robust
    _, b = _robust()
    assert [r.cost for r in a.rounds] == [r.cost for r in b.rounds]
    assert a.scenarios == b.scenarios
    assert np.array_equal(a.x, b.x)
    lines = a.table().splitlines()
    assert lines[-1] == f"returned: round {a.rounds[a.chosen].index}"
    assert lines[-1 - len(a.rounds):-1] == [r.line() for r in a.rounds]


def test_robust_tuning_that_cannot_hold_raises_with_its_rounds():
    """One round and a radius limit no controller near the start meets: an error, not a
    result that its own check would find violating."""
    box = UncertaintyBox.from_ranges(RANGES, RELAXED, name="M2")
    strict = dataclasses.replace(SETTINGS, radius_limit=0.5)
    with pytest.raises(DesignError, match="after 1 round") as err:
        tune_robust(pid_structure(REF.Kp, REF.Ki, REF.Kd, REF.Tf), RELAXED, rounds=1,
                    settings=strict, boxes=[box], budget=6, popsize=6, backend="serial",
                    callback=None)
    assert len(err.value.rounds) == 1 and not err.value.rounds[0].holds


def test_restart_moves_the_start():
    s = pid_structure()
    x = s.x0 + np.array([0.1, -0.2, 0.05, 0.0])
    assert np.allclose(restart(s, x).x0, x)
    assert restart(s, x).controller(x).name == s.controller(x).name


def test_diverged_runs_are_graded_by_how_long_they_lasted():
    """'graded': a run that diverged earlier scores worse, several worse than one;
    'order' (the rule the shipped C1 was tuned with): by the first diverged run's place."""
    from robustdesign.design.tune import F_SIMULATION

    s = pid_structure()
    graded, order = TuningObjective(s, "C2"), TuningObjective(s, "C2", divergence="order")
    n = len(graded.runs)
    ok = (None, False, None)
    early = [ok] * (n - 1) + [(0.25, False, None)]
    late = [ok] * (n - 1) + [(0.75, False, None)]
    two = [(0.75, False, None)] + [ok] * (n - 2) + [(0.75, False, None)]
    f = {k: graded._judge(v, 0.9).f for k, v in [("early", early), ("late", late), ("two", two)]}
    assert f["early"] == pytest.approx(F_SIMULATION * 1.75)
    assert f["late"] == pytest.approx(F_SIMULATION * 1.25) and f["two"] == pytest.approx(
        F_SIMULATION * 1.5)
    assert order._judge(early, 0.9).f == order._judge(late, 0.9).f == F_SIMULATION * 2
    assert order._judge(two, 0.9).f == F_SIMULATION * (1 + n)
    assert graded._judge(early, 0.9).stage == "unstable"
    with pytest.raises(ValueError, match="divergence"):
        TuningObjective(s, "C2", divergence="first")
