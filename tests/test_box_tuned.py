"""The shipped C2s of robust tuning (tuned, polished) on the M1 and M2 boxes, by
independent paths.

``tune_robust`` promised its last box check found no closed-loop pole
modulus at or above ``radius_limit`` and no settling time or TNOISE above
``ratio_limit`` of its limit.  Here the loops are built one member at a time
(``UncertaintyBox.members``: ``Plant.linear``, its own ZOH and delay line,
``FamilyMember.closed_loop_poles``) at every gear slope on the corners of the
weakly damped half of each box (every damper and friction factor at its
lower end: where every M2 failure of the pre-box designs lay), and the
nonlinear evaluator judges seeded uniform points that no search of the
design saw.  The overfit C2 shipped before (tests/data) fails the same
corner check.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import robustdesign as rd
from robustdesign.analysis.uncertainty import UncertaintyBox
from robustdesign.design.registry import get
from robustdesign.evaluation.worstcase import evaluate_model

from conftest import weakly_damped_corners

ROOT = Path(__file__).resolve().parent.parent
#: The pairs whose C2 is made by ``tune_robust``.
ROBUST = ("tuned", "polished")
C2 = {n: rd.load_controller(ROOT / "designs" / "controllers" / f"{n}_C2.json") for n in ROBUST}
OVERFIT = rd.load_controller(ROOT / "tests" / "data" / "overfit_tuned_C2.json")
SETTINGS = {n: get(n).defaults()["C2"].box_check()[0]["M2"] for n in ROBUST}


def worst_radius(ctrl, box) -> float:
    return max(float(np.abs(m.closed_loop_poles(ctrl)).max())
               for t in weakly_damped_corners(box) for m in box.members(t))


@pytest.mark.parametrize("name", ROBUST)
@pytest.mark.parametrize("set", ["M1", "M2"])
def test_robust_c2_keeps_the_radius_margin_on_the_weakly_damped_corners(name, set, bench):
    box = UncertaintyBox.from_benchmark(bench, set)
    assert len(weakly_damped_corners(box)) == 2 ** (box.dim - 5)
    assert worst_radius(C2[name], box) < SETTINGS[name].radius_limit


def test_the_overfit_c2_fails_the_same_check(bench):
    assert worst_radius(OVERFIT, UncertaintyBox.from_benchmark(bench, "M2")) > 1.0


@pytest.mark.parametrize("name", ROBUST)
@pytest.mark.parametrize("set", ["M1", "M2"])
def test_robust_c2_meets_the_requirements_at_unseen_box_points(name, set, bench):
    """Uniform points (seed 2026): settling within the set's time, TNOISE below the limit."""
    box = UncertaintyBox.from_benchmark(bench, set)
    for t in box.sample(3, seed=2026, method="uniform"):
        v = evaluate_model(C2[name], box.factors(t), set=set, bench=bench)
        assert v.met, v.failures
        assert v.ratio(bench) < 1.0
