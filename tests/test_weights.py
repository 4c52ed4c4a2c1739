"""Weight shapes (gains and crossover from their own transfer functions) and weight checks."""
from __future__ import annotations

import control
import numpy as np
import pytest

from robustdesign.design.weights import (WeightError, check_weight, constant, high_pass,
                                         low_pass, second_order, shaping)


def mag(W, w):
    num, den = control.tf(W).num[0][0], control.tf(W).den[0][0]
    return abs(np.polyval(num, 1j * w) / np.polyval(den, 1j * w))


@pytest.mark.parametrize("make,dc,wc,hf", [(low_pass, 1e3, 10.0, 0.5),
                                           (low_pass, 20.0, 300.0, 0.1),
                                           (high_pass, 0.01, 100.0, 10.0),
                                           (high_pass, 0.2, 5.0, 3.0)])
def test_first_order_shapes(make, dc, wc, hf):
    W = make(dc, wc, hf)
    assert W.nstates == 1
    assert mag(W, 0.0) == pytest.approx(dc, rel=1e-12)
    assert mag(W, wc) == pytest.approx(1.0, rel=1e-12)
    assert mag(W, 1e9) == pytest.approx(hf, rel=1e-6)
    assert np.all(np.linalg.eigvals(W.A).real < 0)


def test_performance_weight_is_skogestad_postlethwaite_form():
    # S&P 2005 eq. 2.105: wP = (s/M + wb)/(s + wb A); M = 2, A = 1e-3, |wP(j wb')| = 1
    W = low_pass(1e3, 10.0, 0.5)
    wb = -np.linalg.eigvals(W.A)[0].real * 1e3      # pole at -wb A
    ref = control.tf([1 / 2.0, wb], [1.0, wb * 1e-3])
    for w in (0.1, 3.0, 10.0, 1e3):
        assert mag(W, w) == pytest.approx(mag(ref, w), rel=1e-10)


def test_second_order_slope_and_crossover():
    W = second_order(1e4, 10.0, 0.25)
    assert mag(W, 10.0) == pytest.approx(1.0, rel=1e-10)
    assert mag(W, 0.0) == pytest.approx(1e4, rel=1e-10)
    first = low_pass(100.0, 10.0, 0.5)
    for w in (0.01, 0.5, 2.0, 10.0, 1e4):           # S&P eq. 2.106, n = 2: the square
        assert mag(W, w) == pytest.approx(mag(first, w) ** 2, rel=1e-10)
    # between its poles (0.087 rad/s) and zeros (17 rad/s) it falls 40 dB/decade
    assert mag(W, 0.5) / mag(W, 2.0) == pytest.approx(16.0, rel=0.1)


def test_shaping_has_integral_and_lead():
    W = shaping(100.0, 5.0, 20.0, 200.0)
    assert mag(W, 1e-4) == pytest.approx(100.0 * 5.0 / 1e-4, rel=1e-3)
    assert mag(W, 1e7) == pytest.approx(1000.0, rel=1e-3)
    with pytest.raises(WeightError, match="both lead and lag"):
        shaping(1.0, 1.0, lead=10.0)


@pytest.mark.parametrize("args,match", [((1e3, 10.0, 2.0), "dc_gain > 1 > hf_gain"),
                                        ((0.5, 10.0, 0.1), "dc_gain > 1 > hf_gain"),
                                        ((1e3, -1.0, 0.1), "crossover must be a positive")])
def test_low_pass_bad_numbers(args, match):
    with pytest.raises(WeightError, match=match):
        low_pass(*args)


def test_check_weight_errors():
    with pytest.raises(WeightError, match="not proper"):
        check_weight(control.tf([1.0, 0.0, 1.0], [1.0, 1.0]), "Wp")
    with pytest.raises(WeightError, match="unstable"):
        check_weight(control.tf([1.0], [1.0, -2.0]), "Wp")
    with pytest.raises(WeightError, match="unstable"):
        check_weight(control.tf([1.0], [1.0, 0.0]), "Wp")          # an integrator
    assert check_weight(control.tf([1.0], [1.0, 0.0]), "W1", allow_integrator=True).nstates == 1
    with pytest.raises(WeightError, match="SISO"):
        check_weight(control.ss(np.eye(2) * -1, np.eye(2), np.eye(2), np.zeros((2, 2))))
    with pytest.raises(WeightError, match="continuous"):
        check_weight(control.tf([1.0], [1.0, 0.5], 0.1))
    with pytest.raises(WeightError, match="finite"):
        constant(np.inf)
    assert check_weight(2.0).D[0, 0] == 2.0
