"""Any controller as pole/zero sections: exact at the start, its roots' sides kept everywhere.

References independent of the structure: the shipped controllers' own state-space
frequency responses and eigenvalues, hand-derived root maps, and numpy's polynomial
roots of the candidates' transfer functions.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import robustdesign as rd
from robustdesign.controller import DiscreteController
from robustdesign.design.pole_zero import (RootSection, pair_coordinates, pole_zero_structure,
                                           real_coordinate)
from robustdesign.design.structures import Gain
from robustdesign.design.tune import TuningObjective
from robustdesign.design.tune.rounds import restart

ROOT = Path(__file__).resolve().parent.parent
FILES = sorted((ROOT / "designs" / "controllers").glob("*.json"))
W = np.geomspace(0.1, 6000.0, 120)


def _match_roots(a: np.ndarray, b: np.ndarray) -> float:
    """Largest distance between the roots of ``a`` and their nearest in ``b`` (same count)."""
    assert len(a) == len(b)
    return max(float(np.min(np.abs(b - x))) for x in a) if len(a) else 0.0


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_every_shipped_controller_is_its_own_start(path):
    ctrl = rd.load_controller(path)
    s = pole_zero_structure(ctrl)
    start = s.controller(s.x0)
    assert s.order == ctrl.order == start.order
    ref = ctrl.freqresp(W)
    assert np.max(np.abs(start.freqresp(W) - ref) / np.abs(ref)) < 1e-6
    assert _match_roots(ctrl.poles(), start.poles()) < 1e-6


def test_candidates_keep_their_poles_on_their_side():
    rng = np.random.default_rng(0)
    for name in ("mu_C1", "hinf_C2", "tuned_C2"):          # unstable poles, order 10, PID
        ctrl = rd.load_controller(ROOT / "designs" / "controllers" / f"{name}.json")
        s = pole_zero_structure(ctrl)
        outside = int(np.sum(np.abs(ctrl.poles()) > 1 + 1e-6))
        at_one = int(np.sum(np.abs(ctrl.poles() - 1) < 1e-6))
        for _ in range(20):
            x = s.x0 + rng.normal(0.0, 1.0, s.n_params)
            c = s.controller(x)
            p = np.linalg.eigvals(c.A)          # the series realization, not the sections
            sections = np.concatenate([part.roots(v)[1] for part, v in
                                       zip(s.parts[1:], s.values(x)[1:])])
            assert _match_roots(sections, p) < 1e-6 * max(1.0, np.abs(sections).max())
            assert int(np.sum(np.abs(sections) > 1)) == outside
            assert int(np.sum(sections == 1)) == at_one
            assert c.order == ctrl.order


def test_the_root_maps_by_hand():
    assert real_coordinate(-0.5) == pytest.approx(1 / 3)
    vr, vt = pair_coordinates(0.8 * np.exp(0.25j * np.pi))
    assert (vr, vt) == pytest.approx((4.0, 1 / 3))
    # a non-minimum phase zero at z = 2 over a pole at 0.5: written as 1/0.5
    sec = RootSection("real", 1, "real", 1, (real_coordinate(0.5), real_coordinate(0.5)),
                      outside=(True,))
    num, den = sec.tf(np.array(sec.values), 5e-4)
    assert np.roots(num) == pytest.approx([2.0]) and np.roots(den) == pytest.approx([0.5])


def test_a_nonminimum_phase_and_unstable_controller_round_trips():
    # (z - 1.5)(z + 0.3) / ((z - 1.2)(z^2 - 1.6 z + 0.8)), gain -3
    num = -3.0 * np.poly([1.5, -0.3])
    den = np.poly([1.2, 0.8 + 0.4j, 0.8 - 0.4j]).real
    ctrl = DiscreteController.from_tf(num, den, 5e-4, "odd")
    s = pole_zero_structure(ctrl)
    c = s.controller(s.x0)
    assert np.max(np.abs(c.freqresp(W) - ctrl.freqresp(W)) / np.abs(ctrl.freqresp(W))) < 1e-9
    assert [type(p).__name__ for p in s.parts][0] == "Gain" and s.parts[0].sign == -1.0


def test_a_pole_on_the_unit_circle_is_refused_by_name():
    ctrl = DiscreteController.from_tf([1.0, 0.5], [1.0, 1.0], 5e-4, "at minus one")
    with pytest.raises(ValueError, match=r"pole at -1.*unit circle"):
        pole_zero_structure(ctrl)


def test_restart_keeps_the_fixed_settings():
    s = pole_zero_structure(DiscreteController.from_tf([-2.0, 1.0], [1.0, -0.5], 5e-4))
    x = s.x0 + 0.1
    moved = restart(s, x)
    assert np.allclose(moved.x0, x) and moved.parts[0].sign == -1.0
    assert Gain(2.0, sign=-1.0).moved([3.0]).sign == -1.0


def test_the_objective_scores_the_start_as_the_evaluator_scores_the_design(bench):
    """The tuner sees the shipped C1 itself: V_nom at the start is the Evaluator's."""
    ctrl = rd.load_controller(ROOT / "designs" / "controllers" / "lmi_C1.json")
    s = pole_zero_structure(ctrl)
    score = TuningObjective(s, "C1", bench, integrator="rk4")(s.x0)
    ev = rd.Evaluator(bench, keep_signals=False).evaluate(ctrl, ctrl)
    assert score.feasible
    assert score.cost == pytest.approx(ev.sets["nom"].V, rel=1e-6)


def test_tuned_starts_from_a_shipped_design_and_never_loses_it(bench):
    from robustdesign.design.tune import TunedDesign, design_tuned

    family = rd.PlantFamily.from_benchmark(bench)
    start = rd.load_controller(ROOT / "designs" / "controllers" / "lmi_C1.json")
    spec = TunedDesign("C1", budget=14, sigma=0.01, start="lmi", popsize=6, backend="serial",
                       workers=1, integrator="rk4")
    res = design_tuned(family, spec, bench=bench)
    assert res.controller.order == start.order
    ev = rd.Evaluator(bench, keep_signals=False)
    assert ev.evaluate(res.controller, res.controller).sets["nom"].V <= \
        ev.evaluate(start, start).sets["nom"].V * (1 + 1e-9)
    with pytest.raises(ValueError, match="neither a shipped design"):
        design_tuned(family, TunedDesign("C1", budget=4, sigma=0.1, start="nope"), bench=bench)
