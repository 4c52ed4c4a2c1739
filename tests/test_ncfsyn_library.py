"""Why the loop-shaping design keeps its own ``ncfsyn`` ("where ours is better").

python-control has no normalized-coprime-factor synthesis; the library route
is ``control.hinfsyn`` (SLICOT SB10AD) on the equivalent four-block problem
``|| [I; K] (I - G K)^-1 [I, G] ||_oo`` (Skogestad & Postlethwaite 2005,
eq. 9.64-9.66; McFarlane & Glover 1990).  Both find the same optimum
``gamma_min`` (the library by gamma iteration, ours in closed form from two
Riccati equations, eq. 9.66).  The differences the test shows: the library
returns only its near-optimal controller (no way to ask for the robust
suboptimal ``1.1 gamma_min`` that S&P recommend), and on the benchmark's
lightly damped shaped plant that near-optimal controller does not even
stabilize the loop, while ours does, at the gamma it claims.
"""
from __future__ import annotations

import control
import numpy as np
import pytest

from robustdesign.analysis.family import PlantFamily
from robustdesign.design import registry
from robustdesign.design.loopshape import _shifted, ncfsyn


def four_block(G: control.StateSpace) -> control.StateSpace:
    """Generalized plant of ``[I; K](I - G K)^-1 [I, G]``: w = (output, input)
    disturbances, z = (y, u), measurement y, positive feedback u = K y."""
    A, B, C, D = G.A, G.B, G.C, G.D
    n, d = A.shape[0], float(D[0, 0])
    Bw = np.hstack([np.zeros((n, 1)), B])
    return control.ss(A, np.hstack([Bw, B]),
                      np.vstack([C, np.zeros((1, n)), C]),
                      np.array([[1.0, d, d], [0.0, 0.0, 1.0], [1.0, d, d]]))


def _peak(G, K, omega) -> float:
    """max over omega of the largest singular value of [I; K](I - G K)^-1 [I, G]."""
    out = 0.0
    for w in omega:
        g = complex(control.evalfr(G, 1j * w))
        k = complex(control.evalfr(K, 1j * w))
        m = np.array([[1.0], [k]]) / (1.0 - g * k) @ np.array([[1.0, g]])
        out = max(out, np.linalg.svd(m, compute_uv=False)[0])
    return out


def _max_real_pole(G, K) -> float:
    return float(np.max(control.feedback(G, K, sign=1).poles().real))


def test_same_optimum_as_the_library_on_a_textbook_plant():
    """G = 1/s: gamma_min = sqrt(2) in closed form (S&P eq. 9.66 with X = Z = 1)."""
    G = control.ss(control.tf([1.0], [1.0, 0.0]))
    _, _, gam, _ = control.hinfsyn(four_block(G), 1, 1)
    ours = ncfsyn(G)
    assert ours.gamma_min == pytest.approx(np.sqrt(2.0), rel=1e-12)
    assert gam == pytest.approx(ours.gamma_min, rel=1e-6) and gam >= ours.gamma_min


@pytest.fixture(scope="module")
def shaped():
    """The w-plane shaped plant W2 G W1 of the shipped loop-shaping C1 (order 11)."""
    fam = PlantFamily.from_benchmark()
    method = registry.get("loopshape")
    res = method.design(fam, method.defaults()["C1"])
    return _shifted(res.shaped, res.shift)


def test_on_the_benchmark_shaped_plant_ours_stabilizes_the_library_does_not(shaped):
    ours = ncfsyn(shaped)                            # gamma = 1.1 gamma_min
    K_lib, _, gam, _ = control.hinfsyn(four_block(shaped), 1, 1)
    # the same optimum, found two ways
    assert gam == pytest.approx(ours.gamma_min, rel=1e-6)
    # ours: a stabilizing controller achieving the gamma it claims (dense grid)
    omega = np.logspace(-2, 4, 3000)
    assert _max_real_pole(shaped, ours.controller) < 0
    peak = _peak(shaped, ours.controller, omega)
    assert peak <= ours.gamma * (1 + 1e-6) and peak >= ours.gamma_min * (1 - 1e-6)
    # the library's near-optimal controller: the closed loop has a right-half-plane pole
    assert _max_real_pole(shaped, K_lib) > 0
