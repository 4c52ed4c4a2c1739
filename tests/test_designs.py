"""Contract test over every shipped design (designs/controllers/*_{C1,C2}.json).

Each pair must meet every requirement of the benchmark on the evaluator, and
beat the reference PID where the requirements ask it to: C1 on V_nom, C2 on V1 and
V2 (the PID's figures are computed here, not typed in); and every pair at the
cost the box requirement asks of it (V <= 135); ``polished`` the lowest, and
``tuned`` the lowest of the pairs made by one method alone.
"""
from __future__ import annotations

from pathlib import Path

import pytest

import robustdesign as rd
from robustdesign.evaluation import Evaluator
from robustdesign.report import discover_designs

DESIGNS = Path(__file__).resolve().parent.parent / "designs" / "controllers"
PAIRS = discover_designs(DESIGNS)


@pytest.fixture(scope="module")
def evaluator():
    return Evaluator(keep_signals=False)


@pytest.fixture(scope="module")
def pid_scores(evaluator):
    ev = evaluator.evaluate(rd.reference_pid())
    return {s: ev.sets[s].V for s in ("nom", "M1", "M2")}


#: The box requirement: every shipped method's pair at V <= 135.
V_LIMIT = 135.0


@pytest.fixture(scope="module")
def evaluations(evaluator):
    out = {}
    for name, paths in PAIRS:
        assert set(paths) == {"C1", "C2"}, f"{name}: ship both C1 and C2"
        out[name] = evaluator.evaluate(rd.load_controller(paths["C1"]),
                                       rd.load_controller(paths["C2"]))
    return out


@pytest.mark.parametrize("name,paths", PAIRS, ids=[n for n, _ in PAIRS])
def test_design_meets_requirements_and_beats_pid(name, paths, evaluations, pid_scores):
    ev = evaluations[name]
    assert ev.met, f"{name}: " + "; ".join(ev.failures)
    assert ev.sets["nom"].V < pid_scores["nom"]
    assert ev.sets["M1"].V < pid_scores["M1"] and ev.sets["M2"].V < pid_scores["M2"]


@pytest.mark.parametrize("name", [n for n, _ in PAIRS])
def test_design_costs_at_most_the_issue_limit(name, evaluations):
    """V recomputed from the three sets' costs with the benchmark's betas (paper eq. 20)."""
    ev, c = evaluations[name], rd.load_benchmark().cost
    V = c.beta_nom * ev.sets["nom"].V + c.beta_1 * ev.sets["M1"].V + c.beta_2 * ev.sets["M2"].V
    assert ev.V == pytest.approx(V, rel=1e-12)
    assert ev.V <= V_LIMIT, f"{name}: V = {ev.V:.2f}"


def test_polished_is_the_lowest_cost_and_tuned_the_lowest_of_one_method(evaluations):
    """``polished`` starts from mu's C1 and tuned's C2: it must beat both pairs."""
    costs = {n: ev.V for n, ev in evaluations.items()}
    assert "polished" in costs and min(costs, key=costs.get) == "polished", costs
    own = {n: v for n, v in costs.items() if n != "polished"}
    assert min(own, key=own.get) == "tuned", own
