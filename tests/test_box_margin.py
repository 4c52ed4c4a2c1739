"""A stability margin on a grown box, the corners in the nonlinear check, margin scenarios.

Checked against references the check does not use: the closed-loop poles of the
models at the points it reports (``FamilyMember.closed_loop_poles``), the
evaluator run model by model at every corner (``evaluate_model``), and python-control's
closed-loop poles on a dense grid of a grown box of one's own.
"""
from pathlib import Path

import control
import numpy as np
import pytest

import robustdesign as rd
from robustdesign.analysis import UncertaintyBox
from robustdesign.analysis.multilinear import MultilinearTF
from robustdesign.design.box import BoxDesignError, BoxRequirement, design_for_box
from robustdesign.design.hinf import MixedSensitivitySpec, hinf_mixsyn
from robustdesign.design.lmi.design import LMIDesign
from robustdesign.design.method import target_members
from robustdesign.design.qft.design import QFTDesign
from robustdesign.design.tune import Scenario, TuningObjective
from robustdesign.design.structures import pid_structure
from robustdesign.design.weights import constant, high_pass
from robustdesign.evaluation.boxcheck import BoxSettings, check_box
from robustdesign.evaluation.checks import linearized_radii
from robustdesign.evaluation.worstcase import evaluate_model

DATA = Path(__file__).resolve().parent / "data"
#: The loopshape C2 shipped until 2026-12-21: stable on M2, destabilized by M2 grown x1.044.
OLD_LOOPSHAPE = rd.load_controller(DATA / "margin_1044_loopshape_C2.json")
QUICK = dict(samples=64, runs=0, certify=False, margins=False, local_starts=0,
             local_iterations=0)


def test_the_margin_box_finds_the_instability_beyond_m2(bench):
    box = UncertaintyBox.from_benchmark(bench, "M2")
    plain = check_box(OLD_LOOPSHAPE, box, settings=BoxSettings(**QUICK))
    grown = check_box(OLD_LOOPSHAPE, box, settings=BoxSettings(**QUICK, stability_scale=1.1))
    assert plain.margin is None and plain.worst_radius < 1.0      # stable on M2 itself
    assert not grown.within and grown.margin_radius > 1.0
    off = [o for o in grown.offending(4) if o.linear_only]
    assert len(off) == 1 and "grown x1.1" in off[0].why
    # outside M2 (Ja below 0.7), and unstable by the poles of its own models
    assert min(off[0].factors[k] for k in ("Ja1", "Ja2", "Ja3")) < 0.7 - 1e-9
    members = box.scaled(1.1).members(off[0].point)
    assert max(float(np.abs(m.closed_loop_poles(OLD_LOOPSHAPE)).max()) for m in members) > 1.0


def test_the_corners_join_the_nonlinear_runs(bench):
    box = UncertaintyBox.from_ranges({"k1": 0.1, "d1": 0.2, "fm": 0.2}, bench, name="M1")
    pid = rd.reference_pid(bench)
    base = dict(samples=4, runs=1, certify=False, margins=False, local_starts=0,
                local_iterations=0)
    without = check_box(pid, box, settings=BoxSettings(**base))
    with_ = check_box(pid, box, settings=BoxSettings(**base, nonlinear_corners=True))
    assert with_.nonlinear.runs == without.nonlinear.runs + 8
    # the evaluator model by model at every corner: the worst ratio is among the check's
    ratios = [evaluate_model(pid, box.factors(c), "M1", bench).ratio(bench)
              for c in box.corners()]
    assert with_.worst_ratio >= max(ratios) - 1e-12


def test_a_linear_scenario_is_screened_not_run(bench):
    factors = {"Ja1": 0.6, "k1": 1.4}
    sc = Scenario.from_factors("beyond", "M2", factors, linear=True)
    plain = TuningObjective(pid_structure(), "C2", bench)
    obj = TuningObjective(pid_structure(), "C2", bench, scenarios=(sc,))
    assert len(obj.runs) == len(plain.runs)
    c = obj.controller(obj.structure.x0)
    ref = max(r for _, r in linearized_radii(sc.plant(bench), c, bench.h,
                                             delay=bench.control.delay_samples))
    assert obj.scenario_radii(c) == pytest.approx([ref], rel=1e-12)
    # held to stability alone: a radius above radius_limit is no violation for it
    margin_only = TuningObjective(pid_structure(), "C2", bench, scenarios=(sc,),
                                  radius_limit=0.9)
    ruled = TuningObjective(pid_structure(), "C2", bench, radius_limit=0.9, scenarios=(
        Scenario.from_factors("inside", "M2", factors),))
    assert margin_only._radius_violation([0.99]) == 0.0
    assert ruled._radius_violation([0.99]) == pytest.approx(0.9)


def test_margin_requirements_are_checked_and_refused_where_not_taken():
    with pytest.raises(ValueError, match="margin must be a finite number >= 1"):
        BoxRequirement("M2", margin=0.9)
    with pytest.raises(ValueError, match="margin must be"):
        BoxRequirement("M2", margin=float("inf"))
    with pytest.raises(ValueError, match="lmi: a box requirement with a stability margin"):
        LMIDesign("C2", rd.reference_pid(), 0.9995,
                  boxes=(BoxRequirement("M2", 0.9995, margin=1.1),))
    with pytest.raises(ValueError, match="qft: a box requirement with a stability margin"):
        QFTDesign("C2", box=BoxRequirement("M2", margin=1.2))
    assert BoxRequirement("M2").grown_box() is None
    assert BoxRequirement("M2", margin=1.1).grown_box()["Ja1"].lower == pytest.approx(0.67)


J1, J2, H = 1e-3, 2e-3, 1e-3
SERVO = MultilinearTF(num={"": [J2, 0, 0], "c": [1, 0], "k": [1]},
                      den={"": [J1 * J2, 0, 0, 0, 0], "c": [J1 + J2, 0, 0, 0],
                           "k": [J1 + J2, 0, 0]})


def _grid_radius(ctrl, box, n: int = 15) -> float:
    """python-control's largest closed-loop pole modulus on an n x n grid of ``box``."""
    K = control.ss(*(getattr(ctrl, m) for m in "ABCD"), ctrl.dt)
    pts = np.array(np.meshgrid(np.linspace(-1, 1, n), np.linspace(-1, 1, n))).reshape(2, -1).T
    return max(float(np.abs(control.poles(control.feedback(K * box.members(t)[0].discrete[0, 0],
                                                           1))).max()) for t in pts)


def test_the_shared_loop_keeps_a_grown_box_stable_or_says_it_cannot():
    box = UncertaintyBox.from_model(SERVO, {"k": (40.0, 60.0), "c": (0.005, 0.02)}, h=H,
                                    delay=1, name="servo")
    fam = box.family(box.corners())
    weights = MixedSensitivitySpec(Wp=constant(1e-3), Wu=high_pass(1e-3, 30.0, 10.0),
                                   integral=1.0, Wn=1e-3, shift=0.1)

    def make(order=None):
        return hinf_mixsyn(fam["servo k=40 c=0.02"], weights, order=order, name="hinf")

    full = make(None)
    req = BoxRequirement(box, radius=0.9999, samples=16, rounds=3, margin=1.3)
    res, rounds = design_for_box(make, full, target_members(fam, "C2"), req, lambda c: True)
    assert any(r.box == "servo x1.3" for r in rounds)
    assert _grid_radius(res.controller, box.scaled(1.3)) < 1.0
    # at x1.4 every order of this design is unstable somewhere: the loop must refuse
    assert _grid_radius(full.controller, box.scaled(1.4)) > 1.0
    with pytest.raises(BoxDesignError, match=r"stays stable on servo x1.4"):
        design_for_box(make, full, target_members(fam, "C2"),
                       BoxRequirement(box, radius=0.9999, samples=16, rounds=3, margin=1.4),
                       lambda c: True)
