"""Glover-McFarlane loop shaping: what ncfsyn and loopshape promise.

* gamma_min on a published textbook case (Skogestad & Postlethwaite 2005,
  Example 9.3: the "disturbance process" G = 200/((10s+1)(0.05s+1)^2) shaped by
  W1 = (s+2)/s gives gamma_min = 2.34) and on G = 1/s (hand-derived: X = Z = 1,
  gamma_min = sqrt(2), S&P eq. 9.66);
* the coprime factor margin of the loop, on a dense frequency grid, equals the
  reported epsilon, is at least 1/gamma and tends to epsilon_max as gamma ->
  gamma_min;
* the shifted design puts every pole of the design loop left of -sigma;
* the reduced controller's error is within the balanced-truncation bound;
* a run is deterministic; bad input gets a clear error.
"""
from __future__ import annotations

import control
import numpy as np
import pytest

from robustdesign.analysis.family import PlantFamily
from robustdesign.design.loopshape import coprime_margin, glover_mcfarlane, ncfsyn, plant_w_plane
from robustdesign.design.weights import WeightError, shaping

#: S&P 2005 Example 9.3 (section 9.4.3): published gamma_min (2 decimals).
SP_EXAMPLE_9_3_GAMMA_MIN = 2.34


@pytest.fixture(scope="module")
def family():
    return PlantFamily.from_benchmark(sets=("nom",))


@pytest.fixture(scope="module")
def design(family):
    return glover_mcfarlane(family["nom / k1=58.35"], shaping(200.0, 2.8, 65.0, 440.0), shift=2.8)


def grid_margin(G, K, omega):
    """1 / max sigma([1; K](1 - G K)^-1 [1, G]) on a grid, from frequency responses only."""
    g = np.array([complex(control.evalfr(G, 1j * w)) for w in omega])
    k = np.array([complex(control.evalfr(K, 1j * w)) for w in omega])
    peak = np.abs(1 / (1 - g * k)) * np.sqrt(1 + abs(k) ** 2) * np.sqrt(1 + abs(g) ** 2)
    return 1 / peak.max()


def disturbance_process():
    s = control.tf("s")
    return control.ss(200 / ((10 * s + 1) * (0.05 * s + 1) ** 2) * (s + 2) / s)


def test_textbook_gamma_min():
    r = ncfsyn(disturbance_process())
    assert r.gamma_min == pytest.approx(SP_EXAMPLE_9_3_GAMMA_MIN, abs=0.005)
    integ = ncfsyn(control.ss(control.tf([1.0], [1.0, 0.0])))
    assert integ.gamma_min == pytest.approx(np.sqrt(2.0), rel=1e-10)
    np.testing.assert_allclose(integ.X, [[1.0]], rtol=1e-10)
    np.testing.assert_allclose(integ.Z, [[1.0]], rtol=1e-10)


@pytest.mark.parametrize("factor", [1.001, 1.1, 1.5])
def test_margin_of_loop_equals_reported_epsilon(factor):
    G = disturbance_process()
    r = ncfsyn(G, factor)
    omega = np.logspace(-3, 4, 6000)
    b = grid_margin(G, r.controller, omega)
    assert b == pytest.approx(r.epsilon, rel=1e-3)
    assert r.epsilon >= 1 / r.gamma * (1 - 1e-9)
    assert r.epsilon <= r.epsilon_max * (1 + 1e-6)
    if factor < 1.01:
        assert r.epsilon == pytest.approx(r.epsilon_max, rel=2e-3)


def test_benchmark_design_margin_and_shift(design):
    syn, sigma = design.synthesis, design.shift
    Gs_shift = control.ss(design.shaped.A + sigma * np.eye(design.shaped.nstates),
                          design.shaped.B, design.shaped.C, design.shaped.D)
    omega = np.logspace(-2, 5, 5000)
    assert grid_margin(Gs_shift, syn.controller, omega) == pytest.approx(design.epsilon,
                                                                         rel=0.01)
    assert design.info["epsilon (shifted loop)"] == design.epsilon
    assert design.epsilon_max == pytest.approx(1 / syn.gamma_min)
    # prescribed degree of stability: the w-plane loop's poles lie left of -sigma
    Kinf = control.ss(syn.controller.A - sigma * np.eye(syn.controller.nstates),
                      syn.controller.B, syn.controller.C, syn.controller.D)
    cl = control.feedback(control.series(Kinf, design.shaped), 1, sign=1)
    assert np.linalg.eigvals(cl.A).real.max() < -sigma * (1 - 1e-6)


def test_discrete_loop_is_the_w_plane_loop(design, family):
    """The bilinear map is exact: sampled and w-plane loop responses agree."""
    m = family["nom / k1=58.35"]
    h = m.h
    omega = np.array([1.0, 20.0, 80.0, 500.0, 3000.0])
    L_disc = design.full.freqresp(omega) * m.freqresp(omega)
    warped = 2 / h * np.tan(omega * h / 2)
    G = plant_w_plane(m)
    L_w = np.array([complex(control.evalfr(design.continuous * G, 1j * w)) for w in warped])
    np.testing.assert_allclose(L_disc, L_w, rtol=1e-7)


def test_closed_loop_stable_on_design_member(design, family):
    rho = np.abs(family["nom / k1=58.35"].closed_loop_poles(design.controller)).max()
    assert rho < 1.0


def test_reduced_controller_error_within_bound(family):
    res = glover_mcfarlane(family["nom / k1=58.35"], shaping(200.0, 2.8, 65.0, 440.0), shift=2.8,
                    order=7)
    assert res.controller.order == 7 and res.reduction is not None
    omega = np.logspace(-2, np.log10(np.pi / 0.0005), 4000)
    err = np.abs(res.full.freqresp(omega) - res.controller.freqresp(omega)).max()
    assert 0 < err <= res.reduction.bound * (1 + 1e-9)


def test_deterministic(family):
    a = glover_mcfarlane(family[1], shaping(100.0, 5.0, 30.0, 300.0), shift=2.0).controller
    b = glover_mcfarlane(family[1], shaping(100.0, 5.0, 30.0, 300.0), shift=2.0).controller
    for M in "ABCD":
        assert np.array_equal(getattr(a, M), getattr(b, M))


def test_bad_input(family):
    m = family[0]
    with pytest.raises(ValueError, match="factor must exceed 1"):
        ncfsyn(disturbance_process(), 1.0)
    with pytest.raises(WeightError, match="W1 is unstable"):
        glover_mcfarlane(m, control.tf([1.0], [1.0, -3.0]))
    with pytest.raises(WeightError, match="W1 is not proper"):
        glover_mcfarlane(m, control.tf([1.0, 1.0, 1.0], [1.0, 0.0]))
    with pytest.raises(ValueError, match="shift must be >= 0"):
        glover_mcfarlane(m, shaping(100.0, 5.0), shift=-1.0)
    with pytest.raises(ValueError, match="continuous"):
        ncfsyn(control.ss(control.tf([1.0], [1.0, -0.5], 0.1)))


def test_unstable_loop_has_zero_margin():
    assert coprime_margin(control.tf([1.0], [1.0, 0.0]), 1.0) == 0.0   # positive feedback
    assert coprime_margin(control.tf([1.0], [1.0, 0.0]), -1.0) == pytest.approx(2 ** -0.5)

