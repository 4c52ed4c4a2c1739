"""Controller algebra: conversions against closed forms, scipy and python-control."""
from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.signal

from robustdesign import DiscreteController
from robustdesign.analysis import PlantFamily
from robustdesign.analysis.convert import (as_statespace, balanced_truncation, c2d, d2c,
                                           tustin_polynomial,
                                           fractional_delay,
                                           feedback, freqresp, loop, minimal_realization,
                                           parallel, poles, series, zeros)

H = 0.0005
OMEGA = np.logspace(0, np.log10(np.pi / H) - 1e-9, 400)


@pytest.fixture(scope="module")
def lead_lag():
    """A continuous 3rd-order controller: lead, lag and a roll-off."""
    return control.tf([1 / 40, 1], [1 / 400, 1]) * control.tf([1, 5], [1, 0.5]) \
        * control.tf([3000.0], [1, 3000.0]) * 80.0


@pytest.fixture(scope="module")
def nominal_low(bench):
    return PlantFamily.from_benchmark(bench, sets=("nom",))[0]


def _cresp(sys, w):
    return np.array([sys(1j * wi) for wi in np.atleast_1d(w)]).ravel()


# -- c2d / d2c ----------------------------------------------------------------------
def test_tustin_is_the_bilinear_frequency_warp(lead_lag):
    """C_d(e^{jwh}) = C(j (2/h) tan(w h / 2)) (Franklin-Powell-Workman eq. 6.15)."""
    c = c2d(lead_lag, H, "tustin")
    warped = 2 / H * np.tan(OMEGA * H / 2)
    assert np.allclose(c.freqresp(OMEGA), _cresp(lead_lag, warped), rtol=1e-9)


def test_tustin_prewarp_exact_at_the_warp_frequency(lead_lag):
    w0 = 2000.0
    c = c2d(lead_lag, H, "tustin", prewarp=w0)
    assert np.isclose(c.freqresp([w0])[0], _cresp(lead_lag, w0)[0], rtol=1e-10)
    plain = c2d(lead_lag, H, "tustin")
    assert abs(plain.freqresp([w0])[0] / _cresp(lead_lag, w0)[0] - 1) > 1e-3
    alpha = w0 / np.tan(w0 * H / 2)
    assert np.allclose(c.freqresp(OMEGA), _cresp(lead_lag, alpha * np.tan(OMEGA * H / 2)),
                       rtol=1e-9)


def test_tustin_matches_scipy(lead_lag):
    num, den = lead_lag.num[0][0], lead_lag.den[0][0]
    nd, dd, _ = scipy.signal.cont2discrete((num, den), H, method="bilinear")
    ref = DiscreteController.from_tf(np.ravel(nd), dd, H)
    assert np.allclose(c2d(lead_lag, H).freqresp(OMEGA), ref.freqresp(OMEGA), rtol=1e-8)


@pytest.mark.parametrize("num,den", [([1.0], [1.0, 0.0]),
                                     ([2.0, 30.0, 5.0], [1e-3, 1.0, 0.0]),
                                     ([1.0, 4.0, 900.0, 1e4], [1.0, 60.0, 2e5, 3e6, 0.0])])
def test_tustin_polynomial_matches_scipy_and_the_state_space_map(num, den):
    nz, dz = tustin_polynomial(num, den, 2.0 / H)
    nd, dd, _ = scipy.signal.cont2discrete((num, den), H, method="bilinear")
    np.testing.assert_allclose(nz / dz[0], np.ravel(nd), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(dz / dz[0], dd, rtol=1e-9, atol=1e-12)
    ref = c2d(control.tf(num, den), H, "tustin")                 # the balanced state space
    mine = DiscreteController.from_tf(nz, dz, H)
    np.testing.assert_allclose(mine.freqresp(OMEGA), ref.freqresp(OMEGA), rtol=1e-7)


def test_tustin_polynomial_second_order_is_the_hand_formula():
    """b2 c^2 + b1 c + b0, -2 b2 c^2 + 2 b0, b2 c^2 - b1 c + b0 (s = c (z-1)/(z+1)), bit for bit."""
    rng = np.random.default_rng(3)
    c = 2.0 / H
    for _ in range(200):
        p = rng.standard_normal(3) * 10.0 ** rng.uniform(-4, 4, 3)
        hand = np.array([p[0] * c * c + p[1] * c + p[2], -2.0 * p[0] * c * c + 2.0 * p[2],
                         p[0] * c * c - p[1] * c + p[2]])
        assert np.array_equal(tustin_polynomial(p, p, c)[0], hand)


def test_tustin_polynomial_rejects_an_improper_function():
    with pytest.raises(ValueError, match="deg num <= deg den"):
        tustin_polynomial([1.0, 0.0, 0.0], [1.0, 1.0], 2.0 / H)


def test_zoh_matches_scipy_and_step_invariance(lead_lag):
    c = c2d(lead_lag, H, "zoh")
    s = control.ss(lead_lag)
    Ad, Bd, Cd, Dd, _ = scipy.signal.cont2discrete((s.A, s.B, s.C, s.D), H, method="zoh")
    ref = DiscreteController(Ad, Bd, Cd, Dd, H)
    assert np.allclose(c.freqresp(OMEGA), ref.freqresp(OMEGA), rtol=1e-9)
    # step invariance: the sampled step response equals the continuous one
    t = np.arange(200) * H
    _, yc = control.step_response(s, t)
    x, yd = np.zeros(c.order), []
    for _ in t:
        yd.append((c.C @ x)[0] + c.D[0, 0])
        x = c.A @ x + c.B[:, 0]
    assert np.allclose(yd, np.ravel(yc), rtol=1e-6, atol=1e-9 * np.abs(yc).max())


def test_matched_first_order_closed_form():
    """(s + a)/(s + b) -> k (z - e^{-ah}) / (z - e^{-bh}), equal DC gains."""
    a, b = 30.0, 700.0
    c = c2d(control.tf([1, a], [1, b]), H, "matched")
    k = (a / b) * (1 - np.exp(-b * H)) / (1 - np.exp(-a * H))
    ref = DiscreteController.from_tf([k, -k * np.exp(-a * H)], [1, -np.exp(-b * H)], H)
    assert np.allclose(c.freqresp(OMEGA), ref.freqresp(OMEGA), rtol=1e-10)


def test_matched_maps_poles_zeros_and_infinite_zeros(lead_lag):
    c = c2d(lead_lag, H, "matched")
    pc = control.poles(lead_lag)
    assert np.allclose(np.sort_complex(poles(c)), np.sort_complex(np.exp(pc * H)))
    zc = control.zeros(lead_lag)
    want = np.sort_complex(np.concatenate([np.exp(zc * H), [-1.0]]))  # relative degree 1
    assert np.allclose(np.sort_complex(zeros(c)), want, atol=1e-7)
    assert np.isclose(c.dc_gain(), control.dcgain(lead_lag), rtol=1e-9)


def test_matched_with_integrator_matches_gain_at_low_frequency():
    pi = control.tf([2.0, 100.0], [1.0, 0.0])                 # 2 + 100/s
    c = c2d(pi, H, "matched")
    w = 1e-3 * np.pi / H
    assert np.isclose(abs(c.freqresp([w])[0]), abs(_cresp(pi, w)[0]), rtol=1e-10)
    assert np.isclose(poles(c)[0].real, 1.0)


@pytest.mark.parametrize("method,kw", [("tustin", {}), ("tustin", {"prewarp": 800.0}),
                                       ("zoh", {}), ("matched", {})])
def test_d2c_inverts_c2d(lead_lag, method, kw):
    c = c2d(lead_lag, H, method, **kw)
    back = d2c(c, method, **kw)
    w = np.logspace(0, 3.5, 50)
    assert np.allclose(_cresp(back, w), _cresp(lead_lag, w), rtol=1e-6)


def test_c2d_d2c_errors(lead_lag):
    with pytest.raises(ValueError, match="unknown method"):
        c2d(lead_lag, H, "euler")
    with pytest.raises(ValueError, match="prewarp frequency"):
        c2d(lead_lag, H, prewarp=1e5)
    with pytest.raises(ValueError, match="continuous-time"):
        c2d(control.tf([1], [1, 0.5], H), H)
    with pytest.raises(ValueError, match="Tustin method only"):
        c2d(lead_lag, H, "zoh", prewarp=10.0)
    with pytest.raises(ValueError, match="z = -1"):
        d2c(DiscreteController.from_tf([1.0], [1.0, 1.0], H))


# -- interconnections ----------------------------------------------------------------
def test_series_parallel_feedback_frequency_responses():
    a = DiscreteController.from_tf([1.0, -0.9], [1.0, -0.5], H)
    b = DiscreteController.from_tf([0.3, 0.1], [1.0, 0.2], H)
    ga, gb = a.freqresp(OMEGA), b.freqresp(OMEGA)
    assert np.allclose(series(a, b).freqresp(OMEGA), ga * gb)
    assert np.allclose(parallel(a, b).freqresp(OMEGA), ga + gb)
    assert np.allclose(feedback(a, b).freqresp(OMEGA), ga / (1 + ga * gb))
    assert np.allclose(feedback(a, b, sign=1).freqresp(OMEGA), ga / (1 - ga * gb))
    assert np.allclose(feedback(a, 2.0).freqresp(OMEGA), ga / (1 + 2 * ga))
    with pytest.raises(ValueError, match="different sample times"):
        series(a, DiscreteController.from_tf([1.0], [1.0], 0.001))


def test_loop_and_closed_loop_against_closed_loop_matrix(pid, nominal_low):
    L = loop(pid, nominal_low)
    assert np.allclose(freqresp(L, OMEGA), pid.freqresp(OMEGA) * nominal_low.freqresp(OMEGA),
                       rtol=1e-9)
    T = feedback(L)
    want = np.sort_complex(nominal_low.closed_loop_poles(pid))
    assert np.allclose(np.sort_complex(poles(T)), want, atol=1e-9)


# -- order reduction -------------------------------------------------------------------
@pytest.fixture(scope="module")
def high_order():
    """An 8th-order controller with an integrator: PI x lead x two notches x roll-off."""
    s = control.tf("s")
    notch = lambda w, z1, z2: (s ** 2 + 2 * z1 * w * s + w ** 2) / (s ** 2 + 2 * z2 * w * s + w ** 2)
    k = 30 * (1 + 5 / s) * (1 + s / 40) / (1 + s / 400) * notch(90, 0.05, 0.5) \
        * notch(260, 0.1, 0.6) / (1 + s / 3000) ** 2
    return c2d(k, H, "tustin", name="eighth order")


@pytest.mark.parametrize("r", [1, 2, 3, 5, 7])
def test_balanced_truncation_bound_holds_on_the_grid(high_order, r):
    red = balanced_truncation(high_order, r)
    assert red.controller.order == r and red.n_unstable == 1
    w = np.concatenate([np.logspace(-1, np.log10(np.pi / H), 4000), [np.pi / H]])
    err = np.abs(high_order.freqresp(w) - red.controller.freqresp(w))
    assert err.max() <= red.bound * (1 + 1e-9) + 1e-12
    # the integrator is kept exactly
    assert np.min(np.abs(poles(red.controller) - 1.0)) < 1e-9
    assert str(red).startswith("balanced truncation")


def test_hankel_values_match_python_control_on_a_stable_controller(high_order):
    """The bilinear map preserves Hankel singular values, so python-control's
    continuous ``hsvd`` of the Tustin inverse is an independent reference."""
    stable = series(high_order, DiscreteController.from_tf([1.0, -1.0], [1.0, -0.999], H))
    stable = minimal_realization(stable)                   # the integrator cancels
    red = balanced_truncation(stable, 3)
    assert red.n_unstable == 0
    assert np.allclose(red.hsv, control.hsvd(d2c(stable, "tustin")), rtol=1e-6)
    assert np.isclose(red.bound, 2 * red.hsv[3:].sum())


def test_balanced_truncation_rejects_too_low_order(high_order):
    with pytest.raises(ValueError, match="number of unstable poles"):
        balanced_truncation(high_order, 0)


def test_minimal_realization_keeps_the_response():
    a = DiscreteController.from_tf([1.0, -0.5], [1.0, -0.2], H)
    b = DiscreteController.from_tf([1.0, 0.3], [1.0, -0.5], H)
    big = series(a, b)
    small = minimal_realization(big)
    assert (big.order, small.order) == (2, 1)
    assert np.allclose(small.freqresp(OMEGA), big.freqresp(OMEGA))


# -- fractional delay --------------------------------------------------------------------
@pytest.mark.parametrize("D,rtol", [(0.3, 5e-3), (2.5, 1e-4), (6.87, 1e-4), (12.2, 1e-4)])
def test_thiran_is_allpass_with_the_requested_phase_delay(D, rtol):
    """Maximally flat phase delay at DC; the error grows with w h and |D - N|."""
    d = fractional_delay(D, H)
    assert np.all(np.abs(poles(d)) < 1)
    g = d.freqresp(OMEGA)
    assert np.allclose(np.abs(g), 1, atol=1e-12)
    low = OMEGA * H < 0.2                                   # the band of the crossovers
    phase_delay = -np.unwrap(np.angle(g[low])) / (OMEGA[low] * H)
    assert np.allclose(phase_delay, D, rtol=rtol)
    assert abs(phase_delay[0] / D - 1) < 1e-7                # w h = 5e-4


def test_thiran_whole_delay_is_a_pure_shift():
    d = fractional_delay(3, H)
    assert d.order == 3 and np.allclose(d.freqresp(OMEGA), np.exp(-3j * OMEGA * H))
    with pytest.raises(ValueError, match="stable only"):
        fractional_delay(1.2, H, order=4)
