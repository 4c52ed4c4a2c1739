"""The shipped pairs redesigned from their specs, judged by property and stated tolerance.

A redesign on another machine runs other BLAS kernels, so its last digits
differ from the shipped files' (measured across OpenBLAS's Haswell, Zen and
Sandybridge kernels and one or two BLAS threads: the note of the change that
introduced this file).  Each method states how closely it reproduces
(``Method.reproducibility``): the frequency response within a relative
tolerance (not compared for the iterative methods that are chaotic in their
last digits), the same order, its own ``verify()``, every requirement met and
V within a relative slack.  The comparison itself must catch a real change:
a coefficient moved by 1e-3 and a changed spec fail it.

The suite redesigns the methods that take seconds to a minute, each once
(the session fixture ``redesigned``, its tests in one xdist group);
``make reproduce`` (``designs/reproduce.py``) redesigns every method.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import robustdesign as rd
from robustdesign.design import registry
from conftest import REDESIGNED
from robustdesign.design.reproduce import (Reproducibility, compare_pair, comparison_error,
                                           comparison_grid)

SHIPPED = Path(__file__).resolve().parents[1] / "designs" / "controllers"

#: The methods redesigned in the suite (seconds to a minute each); the others
#: (hinf, lmi, qft, tuned: minutes to an hour) by ``make reproduce``.
IN_SUITE = REDESIGNED


def shipped_pair(name: str) -> dict:
    return {k: rd.load_controller(SHIPPED / f"{name}_{k}.json") for k in ("C1", "C2")}


def _nudged(c: rd.DiscreteController, rel: float) -> rd.DiscreteController:
    """``c`` with its largest C coefficient moved by ``rel`` relative."""
    C = c.C.copy()
    i = np.unravel_index(np.argmax(np.abs(C)), C.shape)
    C[i] *= 1 + rel
    return rd.DiscreteController(c.A, c.B, C, c.D, c.dt, c.name)


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.redesigns(n))
                                  for n in IN_SUITE])
def test_redesign_reproduces_the_shipped_pair(name, request, evaluator, benchmark_family):
    fresh = request.getfixturevalue(f"redesigned_{name}")
    rep = compare_pair(name, fresh, shipped_pair(name), registry.get(name).reproducibility,
                       benchmark_family, evaluator)
    assert rep.ok, rep.table()


@pytest.mark.parametrize("name", registry.names())
def test_every_method_states_its_tolerance(name):
    tol = registry.get(name).reproducibility
    assert isinstance(tol, Reproducibility)
    assert tol.cost_rtol <= 1e-2                      # V to 1 % at the loosest
    assert tol.freqresp_rtol is not None or tol.chaotic


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.redesigns(n))
                                  for n in IN_SUITE])
def test_a_nudged_coefficient_fails_the_comparison(name, request, evaluator, benchmark_family):
    """The shipped C2 with one coefficient moved by 1e-3 relative: not reproduced.

    The redesign enters as bare controllers: its ``verify()`` is the test above's."""
    fresh = request.getfixturevalue(f"redesigned_{name}")
    fresh = {k: fresh[k].controller for k in ("C1", "C2")}
    shipped = shipped_pair(name)
    moved = {"C1": shipped["C1"], "C2": _nudged(shipped["C2"], 1e-3)}
    tol = registry.get(name).reproducibility
    rep = compare_pair(name, fresh, moved, tol, benchmark_family, evaluator)
    assert not rep.ok and any("C2: frequency response" in f for f in rep.failures), rep.table()
    assert not any(f.startswith("C1") for f in rep.failures)


def test_a_changed_spec_fails_the_comparison(bench, evaluator, benchmark_family):
    """The sliding C1 spec with its reaching pole moved: another controller, caught."""
    method = registry.get("sliding")
    spec = method.defaults()["C1"]
    changed = dataclasses.replace(
        spec, weights=dataclasses.replace(spec.weights, reaching=0.9 * spec.weights.reaching))
    fresh = method.design(benchmark_family, changed, bench=bench)
    err = comparison_error(fresh.controller, shipped_pair("sliding")["C1"])
    assert err > 100 * method.reproducibility.freqresp_rtol


def test_comparison_error_against_a_hand_value():
    """C(z) = k: the relative error of k (1 + e) against k is e at every frequency."""
    a = rd.DiscreteController.from_tf([2.0 * (1 + 3e-5)], [1.0], 5e-4)
    b = rd.DiscreteController.from_tf([2.0], [1.0], 5e-4)
    assert comparison_error(a, b) == pytest.approx(3e-5, rel=1e-9)
    w = comparison_grid(5e-4)
    assert w[0] == pytest.approx(0.1) and w[-1] < np.pi / 5e-4 and np.all(np.diff(w) > 0)


def test_chaotic_tolerance_must_say_why():
    with pytest.raises(ValueError, match="say why"):
        Reproducibility(freqresp_rtol=None)
    with pytest.raises(ValueError, match="cost_rtol"):
        Reproducibility(cost_rtol=0.0)
