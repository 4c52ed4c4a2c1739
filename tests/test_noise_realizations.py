"""Every shipped pair meets the requirements under noise realizations other than the
definition's.

The definition fixes one noise sequence (``[noise] seed``), and a design tuned
until a settling time touches its limit can be tuned to that sequence's last
samples: a C1 polished to Ts4 = 2.998 s on Mnom settled in up to 3.14 s, over
3 s in 5 of 20 other realizations.  A design with room keeps its settling times
and TNOISE within their limits whatever the realization; the check here runs
the whole benchmark (C1 on Mnom and its gain and delay tests, C2 on the twenty
listed models) with other seeds of the same noise.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

import robustdesign as rd
from robustdesign.evaluation import Evaluator
from robustdesign.report import discover_designs

PAIRS = discover_designs(Path(__file__).resolve().parent.parent / "designs" / "controllers")
#: Noise seeds other than the definition's (2004).
SEEDS = (1, 2, 3, 4, 5)


def _with_seed(bench, seed: int):
    return dataclasses.replace(bench, noise=dataclasses.replace(bench.noise, seed=seed))


def test_another_seed_is_another_realization_and_nothing_else(bench):
    """The evaluator's runs see the new noise: same level, uncorrelated, same disturbances."""
    a, b = (Evaluator(_with_seed(bench, s), keep_signals=False).simulator.sequence
            for s in (bench.noise.seed, SEEDS[0]))
    assert a.noise.std() == pytest.approx(b.noise.std(), rel=0.02)
    assert abs(float((a.noise * b.noise).mean())) < 0.02 * float((a.noise ** 2).mean())
    assert (a.w == b.w).all() and (a.v == b.v).all() and (a.holding == b.holding).all()


@pytest.mark.parametrize("name,paths", PAIRS, ids=[n for n, _ in PAIRS])
def test_pair_meets_the_requirements_under_other_noise(name, paths, bench):
    c1, c2 = (rd.load_controller(paths[k]) for k in ("C1", "C2"))
    for seed in SEEDS:
        ev = Evaluator(_with_seed(bench, seed), keep_signals=False).evaluate(c1, c2)
        assert ev.met, f"{name}, noise seed {seed}: " + "; ".join(ev.failures)


def test_a_c1_tuned_to_the_definitions_noise_fails_under_another(bench):
    """The check catches what it is for: mu's C1 polished without a margin (V_nom 51.09,
    Ts4 = 2.998 s on the definition's noise; tests/data) settles in over 3 s under one of
    the seeds above (3.137 s at seed 5), where the shipped polished C1 settles in 2.71 s."""
    c1 = rd.load_controller(Path(__file__).resolve().parent / "data" / "noise_overfit_C1.json")
    req = bench.requirements
    slowest = {}
    for seed in SEEDS:
        m = Evaluator(_with_seed(bench, seed), keep_signals=False).evaluate(
            c1, quick=True).sets["nom"].metrics
        slowest[seed] = max(m[k] for k in ("Ts1", "Ts2", "Ts3", "Ts4"))
    assert max(slowest.values()) > 1.02 * req.settle_max_nom_M1, slowest
