"""Certified robust stability over a box of a plant of one's own (MultilinearTF).

Every certified scale is checked against an independent reference: the
closed-loop poles of the sampled loop built here from scipy's ZOH
(``scipy.signal.cont2discrete``) and numpy's polynomial roots, on dense
parameter grids of the certified box, and exact margins where they are known.
"""
import math

import control
import numpy as np
import pytest
import scipy.signal

import robustdesign as rd
from robustdesign.analysis import UncertaintyBox, robust_stability
from robustdesign.analysis.models import PlantError
from robustdesign.analysis.multilinear import MultilinearTF
from robustdesign.analysis.tf_certificate import (CertificateError, certified_margin_tf,
                                                  certify_tf)

J1, J2, H = 1e-3, 2e-3, 1e-3
SERVO = MultilinearTF(num={"": [J2, 0, 0], "c": [1, 0], "k": [1]},
                      den={"": [J1 * J2, 0, 0, 0, 0], "c": [J1 + J2, 0, 0, 0],
                           "k": [J1 + J2, 0, 0]})
# the load angle: non-collocated, its lightly damped resonance (c -> 0) sets the margin
LOAD = MultilinearTF(num={"c": [1, 0], "k": [1]},
                     den={"": [J1 * J2, 0, 0, 0, 0], "c": [J1 + J2, 0, 0, 0],
                          "k": [J1 + J2, 0, 0]})
S = control.tf("s")


def lead(gain, zero=10.0, pole=100.0, name="lead"):
    return rd.DiscreteController.from_control(
        control.c2d(gain * (1 + S / zero) / (1 + S / pole), H, "tustin"), name)


def reference_radius(tf, ctrl, delay, points):
    """Largest closed-loop pole modulus at each parameter point: ZOH by scipy,
    the characteristic polynomial den_C den_P z^d + num_C num_P, numpy's roots."""
    if ctrl.order:
        Ct = control.ss2tf(ctrl.A, ctrl.B, ctrl.C, ctrl.D)
        num_c, den_c = np.asarray(Ct.num[0][0], float), np.asarray(Ct.den[0][0], float)
    else:
        num_c, den_c = np.asarray(ctrl.D, float).ravel(), np.ones(1)
    out = []
    for values in points:
        N, D = tf.coefficients(values)
        nd, dd, _ = scipy.signal.cont2discrete((N[::-1], D[::-1]), ctrl.dt, method="zoh")
        nd = np.trim_zeros(np.atleast_1d(np.squeeze(nd)), "f")
        char = np.polyadd(np.polymul(np.polymul(den_c, dd), np.r_[1.0, np.zeros(delay)]),
                          np.polymul(num_c, nd))
        out.append(np.abs(np.roots(char)).max())
    return np.array(out)


def grid_points(box, scale, n):
    """An ``n x n`` grid (or ``n`` points) of the box scaled by ``scale``, by name."""
    sb = box.scaled(scale)
    axes = [np.linspace(p.lower, p.upper, n) for p in sb.parameters]
    mesh = np.meshgrid(*axes)
    return [dict(zip(sb.names, vals)) for vals in zip(*(m.ravel() for m in mesh))]


def test_reference_radius_is_python_control():
    ctrl = lead(0.89)
    G = control.c2d(SERVO(k=50.0, c=0.01), H, "zoh") * control.tf([1], [1, 0], H)
    poles = control.poles(control.feedback(control.ss(ctrl.A, ctrl.B, ctrl.C, ctrl.D, H) * G, 1))
    assert reference_radius(SERVO, ctrl, 1, [{"k": 50.0, "c": 0.01}])[0] == pytest.approx(
        np.abs(poles).max(), abs=1e-9)


def test_one_parameter_exact_margin():
    """k/s under P control with one sample of delay: z^2 - z + k h Kp, unstable from
    k h Kp = 1 (Jury), so for k in [50, 150] about 80 the margin is 20/70 = 2/7."""
    tf = MultilinearTF(num={"k": [1]}, den={"": [1, 0]})
    box = UncertaintyBox.from_model(tf, {"k": (50.0, 80.0, 150.0)}, h=0.01, delay=1)
    P = rd.DiscreteController.from_tf([1.0], [1.0], 0.01, "P")
    lower, cert = certified_margin_tf(P, box, upper=2 / 7)
    assert 0.8 * 2 / 7 <= lower < 2 / 7
    assert cert.check(P, box)
    with pytest.raises(CertificateError, match="not certified"):
        certify_tf(P, box, 2 / 7 * 1.01)          # beyond the exact margin: no proof


def test_servo_certified_against_dense_pole_grid():
    ctrl = lead(0.89)
    box = UncertaintyBox.from_model(SERVO, {"k": (40.0, 60.0), "c": (0.005, 0.02)}, h=H,
                                    delay=1, name="servo")
    res = robust_stability(ctrl, box, samples=32, margins=False)
    assert res.proven and res.margin_lower <= res.margin_upper
    assert res.margin_lower >= 0.8 * res.margin_upper
    # the certificate pushed past the found bound (to 1.05 x), not stopped below it
    alone, _ = certified_margin_tf(ctrl, box, upper=1.05 * res.margin_upper, rel=0.002, steps=8)
    assert alone >= 0.8 * res.margin_upper
    r = reference_radius(SERVO, ctrl, 1, grid_points(box, alone, 41))
    assert r.max() < 1
    # the reference sees the instability just above the found bound
    r_out = reference_radius(SERVO, ctrl, 1, grid_points(box, 1.02 * res.margin_upper, 21))
    assert r_out.max() > 1
    assert "proven stable over the servo box" in res.table()
    d = res.to_dict()["margin"]
    assert d["proven"] and d["certificate"]["items"] == res.certificate.items


def test_lightly_damped_resonance():
    """The margin is set by a resonance of damping ratio ~1e-3 at 245 rad/s: a log grid
    of 100 frequencies steps 11 % there, wider than the peak (half-width ~0.1 %)."""
    ctrl = lead(0.1, 3.0, 30.0, "low")
    box = UncertaintyBox.from_model(LOAD, {"k": (40.0, 60.0), "c": (0.0004, 0.001, 0.002)},
                                    h=H, delay=1, name="load")
    res = robust_stability(ctrl, box, samples=32, margins=False)
    assert res.margin_lower is not None and res.margin_lower >= 0.8 * res.margin_upper
    assert 200 < res.certificate.critical_omega < 300
    alone, _ = certified_margin_tf(ctrl, box, upper=None, rel=0.002, steps=16)
    assert reference_radius(LOAD, ctrl, 1, grid_points(box, alone, 41)).max() < 1
    # on the ray to the corner (k, c) lowest, the reference's first unstable scale lies
    # between the certified and 1.01 x the found bound: the resonance sets the margin
    scales = np.linspace(res.margin_lower, 1.01 * res.margin_upper, 40)
    r = reference_radius(LOAD, ctrl, 1, [{"k": box.scaled(k)["k"].lower,
                                          "c": box.scaled(k)["c"].lower} for k in scales])
    assert r[0] < 1 and (r >= 1).any()


@pytest.mark.parametrize("gain", [0.3, 1.6])
def test_random_controllers_never_overclaim(gain):
    """Leads of other gains: wherever the certificate proves, the reference agrees."""
    ctrl = lead(gain)
    box = UncertaintyBox.from_model(SERVO, {"k": (40.0, 60.0), "c": (0.005, 0.02)}, h=H,
                                    delay=1, name="servo")
    res = robust_stability(ctrl, box, samples=16, margins=False)
    assert res.margin_lower is not None and res.margin_lower <= res.margin_upper
    alone, _ = certified_margin_tf(ctrl, box, upper=1.05 * res.margin_upper, rel=0.01, steps=6)
    assert reference_radius(SERVO, ctrl, 1, grid_points(box, alone, 31)).max() < 1


def test_tampered_certificate_fails_its_check():
    ctrl = lead(0.89)
    box = UncertaintyBox.from_model(SERVO, {"k": (40.0, 60.0), "c": (0.005, 0.02)}, h=H, delay=1)
    cert = certify_tf(ctrl, box, 1.0)
    assert cert.check(ctrl, box)
    import dataclasses

    fewer = dataclasses.replace(cert, w_lo=cert.w_lo[1:], w_hi=cert.w_hi[1:], lo=cert.lo[1:],
                                hi=cert.hi[1:], angle=cert.angle[1:])
    assert not fewer.check(ctrl, box)                                  # a gap in the tiling
    turned = dataclasses.replace(cert, angle=cert.angle + math.pi)
    assert not turned.check(ctrl, box)                                 # wrong directions
    assert not certify_tf(ctrl, box, 1.0).check(lead(50.0), box)       # unstable nominal


def test_what_cannot_be_certified_is_said():
    ctrl = lead(0.89)
    # a black box: searched, not certified
    black = UncertaintyBox.from_model(lambda k, c: SERVO(k=k, c=c),
                                      {"k": (40.0, 60.0), "c": (0.005, 0.02)}, h=H, delay=1)
    res = robust_stability(ctrl, black, samples=8, margins=False)
    assert res.margin_lower is None and res.certificate is None
    assert "black box" in res.table() and not res.proven
    # the leading coefficient vanishes inside the box: the plant's order changes
    tf = MultilinearTF(num={"": [1]}, den={"J": [1, 0, 0], "": [1, 1]})
    box = UncertaintyBox.from_model(tf, {"J": (-0.5, 0.5, 1.5)}, h=H, delay=1)
    with pytest.raises(CertificateError, match="leading coefficient"):
        certify_tf(rd.DiscreteController.from_tf([0.1], [1.0], H, "P"), box)
    # an unstable nominal loop
    box = UncertaintyBox.from_model(SERVO, {"k": (40.0, 60.0), "c": (0.005, 0.02)}, h=H, delay=1)
    with pytest.raises(CertificateError, match="nominal loop is not stable"):
        certify_tf(lead(50.0), box)
    res = robust_stability(lead(50.0), box, samples=8, margins=False)
    assert not res.stable and res.margin_lower is None
    # a controller at another sample time
    other = rd.DiscreteController.from_control(control.c2d(0.89 * (1 + S / 10) / (1 + S / 100),
                                                           2 * H, "tustin"), "slow")
    with pytest.raises(CertificateError, match="samples at dt = 0.002 s"):
        certify_tf(other, box)


def test_multilinear_tf_input_errors():
    with pytest.raises(PlantError, match="improper"):
        MultilinearTF(num={"": [1, 0, 0]}, den={"": [1, 0]})
    with pytest.raises(PlantError, match="repeats a parameter"):
        MultilinearTF(num={"k*k": [1]}, den={"": [1, 0]})
    with pytest.raises(PlantError, match="finite"):
        MultilinearTF(num={"k": [float("nan")]}, den={"": [1, 0]})
    with pytest.raises(TypeError, match="missing parameter"):
        SERVO(k=1.0)
    # the structure is the model: its coefficients at a point are python-control's
    P = SERVO(k=55.0, c=0.007)
    ref = control.tf([J2, 0.007, 55.0], [J1 * J2, 0.007 * (J1 + J2), 55.0 * (J1 + J2), 0, 0])
    assert np.allclose(P.num[0][0], ref.num[0][0]) and np.allclose(P.den[0][0], ref.den[0][0])


def test_a_fixed_parameter_and_an_integrating_controller():
    """``fixed=`` parameters enter as points; a PI-lead (an integrator) without delay."""
    box = UncertaintyBox.from_model(SERVO, {"k": (40.0, 60.0)}, h=H, delay=1, fixed={"c": 0.01})
    lower, cert = certified_margin_tf(lead(0.89), box, upper=None)
    assert lower >= 1 and cert.check(lead(0.89), box)
    pts = [{"k": k, "c": 0.01} for k in np.linspace(box.scaled(lower)["k"].lower,
                                                    box.scaled(lower)["k"].upper, 201)]
    assert reference_radius(SERVO, lead(0.89), 1, pts).max() < 1
    pi = rd.DiscreteController.from_control(control.c2d(
        0.5 * (1 + 5 / S) * (1 + S / 10) / (1 + S / 100), H, "tustin"), "PI lead")
    box = UncertaintyBox.from_model(SERVO, {"k": (40.0, 60.0), "c": (0.005, 0.02)}, h=H, delay=0)
    res = robust_stability(pi, box, samples=16, margins=False)
    assert res.margin_lower >= 0.8 * res.margin_upper
    alone, _ = certified_margin_tf(pi, box, upper=None, rel=0.01)
    assert reference_radius(SERVO, pi, 0, grid_points(box, alone, 31)).max() < 1


def test_identified_model_is_the_stated_one_and_certifies_alike():
    """A python-control model function whose coefficients are multilinear is identified
    from its corners (checked at random points) and certified as the explicit one."""
    def servo(k, c):                                   # built by s-arithmetic
        s = control.tf("s")
        return (J2 * s ** 2 + c * s + k) / (s * (J1 * J2 * s ** 3 + c * (J1 + J2) * s ** 2
                                                 + k * (J1 + J2) * s))

    ranges = {"k": (40.0, 60.0), "c": (0.005, 0.02)}
    tf = MultilinearTF.identify(servo, ranges)
    for k, c in ((40.0, 0.005), (47.3, 0.0161), (60.0, 0.02)):
        for mine, ref in zip(tf.coefficients({"k": k, "c": c}), SERVO.coefficients({"k": k, "c": c})):
            assert np.allclose(mine, ref, rtol=1e-12, atol=1e-18)
    ctrl = lead(0.89)
    a = certified_margin_tf(ctrl, UncertaintyBox.from_model(tf, ranges, h=H, delay=1), 1.4)[0]
    b = certified_margin_tf(ctrl, UncertaintyBox.from_model(SERVO, ranges, h=H, delay=1), 1.4)[0]
    assert a == pytest.approx(b, rel=1e-6)
    # a normalized denominator is not multilinear: refused, with the point
    with pytest.raises(PlantError, match="not multilinear in its coefficients: at k="):
        MultilinearTF.identify(lambda k, tau: control.tf([k / tau], [1.0, 1.0 / tau, 0.0]),
                               {"k": (2.0, 3.0), "tau": (0.2, 0.3)})


def test_a_cancellation_inside_the_box_bounds_the_certificate():
    """``(s + b) / (s (s^2 + 4.38 s + 3.59))`` under a lag, b from -0.56 to 1.63 about 0.53:
    at ``b = 0`` the zero cancels the integrator and a closed-loop pole sits at ``z = 1``,
    so the exact margin is ``0.5334 / (0.5334 + 0.5609)``.  The branch and bound must not
    halve its way into the range where rounding decides the test (a fuzzing case that
    once certified 0.492, beyond the exact 0.4874)."""
    tf = MultilinearTF(num={"": [1.0, 0.0], "b": [1.0]},
                       den={"": [1.0, 4.37748298, 3.59294199, 0.0], "g": [0.0]})
    b = (-0.560925208453581, 0.5334455375423357, 1.6278162835382524)
    box = UncertaintyBox.from_model(tf, {"b": b, "g": (0.85, 1.0, 1.15)}, h=0.01, delay=1)
    lag = rd.DiscreteController.from_tf([1.6709843209994628, -1.6709843209994628 * 0.6646517642373437],
                                        [1.0, -0.8392789129208471], 0.01, "lag")
    exact = b[1] / (b[1] - b[0])
    lower, cert = certified_margin_tf(lag, box, upper=None)
    assert 0.8 * exact <= lower < exact and cert.check(lag, box)
    assert reference_radius(tf, lag, 1, [{"b": 0.0, "g": 1.0}])[0] == pytest.approx(1.0, abs=1e-9)
    with pytest.raises(CertificateError, match="no exclusion at a point"):
        certify_tf(lag, box, exact * 1.01)
