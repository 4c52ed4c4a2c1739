"""The Hessenberg frequency response (``SisoResponse``) against independent references.

References: the polynomial ratio of a hand-built companion realization (its
transfer function by construction), the batched LU solve of ``ss_response``,
and a realization scaled by a diagonal similarity spanning twelve decades,
which leaves the transfer function unchanged.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import robustdesign as rd
from robustdesign.analysis._response import SisoResponse, ss_response

SHIPPED = Path(__file__).resolve().parent.parent / "designs" / "controllers"
Z = np.exp(1j * np.logspace(-3, np.log10(np.pi / 5e-4), 2000) * 5e-4)


def _companion(num, den):
    """Controllable canonical form of ``num(z) / den(z)`` (monic ``den``, strictly proper)."""
    n = len(den) - 1
    A = np.zeros((n, n))
    A[0] = -np.asarray(den[1:])
    A[1:, :-1] = np.eye(n - 1)
    B = np.zeros((n, 1))
    B[0, 0] = 1.0
    C = np.zeros((1, n))
    C[0, n - len(num):] = num
    return A, B, C, np.zeros((1, 1))


def test_a_lightly_damped_pair_is_its_polynomial_ratio():
    r, th = 0.9995, 0.3                                   # |z| = 0.9995: a sharp peak
    num, den = [0.5, -0.2], [1.0, -2 * r * np.cos(th), r * r]
    g = SisoResponse(*_companion(num, den))(Z)
    ref = np.polyval(num, Z) / np.polyval(den, Z)
    assert np.max(np.abs(g - ref) / np.abs(ref)) < 1e-11


def test_a_badly_scaled_realization_gives_the_same_response():
    A, B, C, D = _companion([1.0, 0.3, -0.1], [1.0, -2.2, 1.7, -0.48])
    S = np.diag([1e-6, 1.0, 1e6])
    g0 = SisoResponse(A, B, C, D)(Z)
    g1 = SisoResponse(np.linalg.solve(S, A @ S), np.linalg.solve(S, B), C @ S, D)(Z)
    assert np.max(np.abs(g1 - g0) / np.abs(g0)) < 1e-10


@pytest.mark.parametrize("path", sorted(SHIPPED.glob("*_C2.json")), ids=lambda p: p.stem)
def test_shipped_controllers_agree_with_the_batched_solve(path):
    c = rd.load_controller(path)
    g = SisoResponse(c.A, c.B, c.C, c.D)
    ref = ss_response(c.A, c.B, c.C, c.D, Z)[:, 0, 0]
    # both are exact to rounding; near the integrator (z = 1 at 1 mrad/s) the condition
    # of zI - A is large and each lands up to ~1e-8 from an exact solve (the tuned C2 of
    # 2026-12-21 at 1.2 mrad/s: 7.9e-9 and 4.8e-9 from a solve refined in long double,
    # 1.3e-8 apart; the one before: ~1e-9 from a 30-digit mpmath solve); at a
    # zero on the circle (qft's at z = -1, |G| ~ 1e-12, from terms of size ~100) the value
    # is rounding noise, so the error is taken relative to |G| + 1e-4 (every shipped C2's
    # gain is above 20 elsewhere on the circle)
    err = np.abs(g(Z) - ref) / (np.abs(ref) + 1e-4)
    assert err.max() < 3e-8
    # point by point: a point's value does not depend on the others evaluated with it
    assert np.array_equal(g(Z[:7]), g(Z)[:7]) and np.array_equal(g(Z[-1:]), g(Z)[-1:])


def test_one_input_and_one_output_only():
    with pytest.raises(ValueError, match="one input and one output"):
        SisoResponse(np.eye(2), np.ones((2, 2)), np.ones((1, 2)), np.zeros((1, 2)))
