"""Sliding-mode design: the poles it claims, the surface's defining properties, files.

Independent references: closed-loop poles of the sampled loop
(``robustdesign.sampled.closed_loop_matrix``, not the design's own algebra),
the transmission zeros of ``(A, B, S)`` (the sliding poles are the zeros of
``S (zI - A)^-1 B``, Utkin & Young 1978), and the algebraic identity of the
reaching law ``S (A + B K) = lam S``.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

import robustdesign as rd
from robustdesign.analysis.convert import balanced_truncation
from robustdesign.analysis.family import PlantFamily
from robustdesign.design.sliding import (BoundaryLayerController, SlidingSpec,
                                         augmented_model, sliding_mode, sliding_surface)

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def family(bench):
    return PlantFamily.from_benchmark(bench, sets=("nom",))


@pytest.fixture(scope="module")
def result(family, bench):
    return sliding_mode(family["nom / k1=37.52"], SlidingSpec(reaching=0.3), bench)


def _match(a, b):
    """Largest distance from each pole of a to the nearest unused pole of b."""
    b = list(b)
    worst = 0.0
    for p in a:
        i = int(np.argmin([abs(p - q) for q in b]))
        worst = max(worst, abs(p - b.pop(i)))
    return worst


def test_closed_loop_has_exactly_the_claimed_poles(result, family):
    member = family[result.member]
    actual = member.closed_loop_poles(result.controller)
    assert actual.size == result.claimed_poles.size == 19
    assert _match(actual, result.claimed_poles) < 1e-8
    assert np.abs(actual).max() < 1


def test_sliding_poles_are_the_zeros_of_the_surface(result, family):
    A, B = augmented_model(family[result.member])
    S = result.surface
    n = A.shape[0]
    pencil = np.block([[A, B], [S, np.zeros((1, 1))]])
    E = scipy.linalg.block_diag(np.eye(n), np.zeros((1, 1)))
    z = scipy.linalg.eigvals(pencil, E)
    z = z[np.isfinite(z)]
    assert z.size == n - 1
    assert _match(result.sliding_poles, z) < 1e-7


def test_reaching_law_holds_for_every_state(result, family):
    A, B = augmented_model(family[result.member])
    S, K = result.surface, result.state_gain
    assert np.allclose(S @ (A + B @ K), result.reaching * S, atol=1e-9 * np.abs(S).max())


def test_observer_poles_are_those_of_the_estimator(result, family):
    d = family[result.member].discrete
    Ao, Co, M = np.array(d.A), np.array(d.C[:1]), result.observer_gain
    assert _match(np.linalg.eigvals(Ao - M @ Co @ Ao), result.observer_poles) < 1e-9


def test_integral_action_and_order(result):
    c = result.controller
    assert c.order == 10
    assert np.min(np.abs(c.poles() - 1.0)) < 1e-12
    assert c.dc_gain() == float("inf")


def test_surface_of_a_double_integrator_by_hand():
    # x1+ = x1 + x2, x2+ = x2 + u: B = [0; 1] is already regular form, the
    # reduced system is x1+ = x1 + x2 with x2 as input, Q = diag(1, r):
    # scalar DARE p = 1 + p - p^2 / (r + p)  =>  p^2 - p - r = 0.
    A = np.array([[1.0, 1.0], [0.0, 1.0]])
    B = np.array([[0.0], [1.0]])
    r = 2.0
    S, poles = sliding_surface(A, B, np.diag([1.0, r]))
    p = (1 + np.sqrt(1 + 4 * r)) / 2
    k1 = p / (r + p)
    assert np.allclose(S / S[0, 1], [[k1, 1.0]])
    assert np.allclose(poles, [1 - k1])


def test_committed_controllers_are_the_registered_designs(bench):
    """The registered specs, designed and truncated here, give the committed files to
    the method's stated tolerance (the last digits move with the BLAS kernels)."""
    from robustdesign.design.registry import get
    from robustdesign.design.reproduce import comparison_error

    fam = PlantFamily.from_benchmark(bench, sets=("nom",))
    tol = get("sliding").reproducibility.freqresp_rtol
    for key, spec in get("sliding").defaults().items():
        fresh = sliding_mode(fam[spec.member], spec.weights, bench)
        reduced = balanced_truncation(fresh.controller, spec.order).controller
        shipped = rd.load_controller(ROOT / "designs" / "controllers" / f"sliding_{key}.json")
        assert shipped.order == reduced.order == spec.order
        assert comparison_error(reduced, shipped) <= tol, key


@pytest.mark.parametrize("kwargs,word", [({"reaching": 1.0}, "reaching"),
                                          ({"tool": -1.0}, "tool"),
                                          ({"process_noise": (1.0,)}, "process_noise")])
def test_bad_spec_is_named(kwargs, word):
    with pytest.raises(ValueError, match=word):
        SlidingSpec(**kwargs)


def test_bad_member_type():
    with pytest.raises(TypeError, match="FamilyMember"):
        sliding_mode("nom")


def test_table_lists_the_design(result):
    text = str(result)
    assert "sliding design" in text and result.member in text and "order" in text


def test_boundary_layer_with_zero_gain_is_the_linear_controller(result, family):
    c = BoundaryLayerController(result, eta=0.0, phi=1.0, member=family[result.member])
    lin = result.controller
    e = np.random.default_rng(0).standard_normal(300) * 1e-3
    c.reset()
    x = np.zeros((lin.order, 1))
    for ek in e:
        u_lin = float((lin.C @ x + lin.D * ek)[0, 0])
        x = lin.A @ x + lin.B * ek
        assert c.step(float(ek)) == pytest.approx(u_lin, rel=1e-9, abs=1e-9)


def test_boundary_layer_reaches_faster_outside_the_layer(result, family):
    # sigma+ = lam sigma - eta sat(sigma / phi) on the design model: from a state
    # with sigma >> phi the surface is approached by eta more per sample.
    member = family[result.member]
    A, B = augmented_model(member)
    S, K = result.surface, result.state_gain
    x = np.linalg.pinv(S) * 10.0                       # sigma = 10
    eta, phi = 0.5, 0.1
    u = (K @ x)[0, 0] - eta * np.clip((S @ x)[0, 0] / phi, -1, 1) / (S @ B)[0, 0]
    sigma_next = (S @ (A @ x + B * u))[0, 0]
    assert sigma_next == pytest.approx(result.reaching * 10.0 - eta, rel=1e-9)


@pytest.mark.parametrize("eta,phi", [(-1.0, 1.0), (1.0, 0.0)])
def test_boundary_layer_bad_parameters(result, family, eta, phi):
    with pytest.raises(ValueError):
        BoundaryLayerController(result, eta, phi, member=family[result.member])
