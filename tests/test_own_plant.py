"""The user's own plant: ``rd.margins(controller, P)`` with python-control
models and plain matrices, against independent references on plants that are not
the benchmark's arm:

* an integrator ``1 / s`` under proportional control with a one-sample delay, whose
  margins follow by hand from ``z^2 - z + g = 0`` (``g = Kp h``);
* a two-mass servo with uncertain stiffness (k = 40, 50, 60 Nm/rad; motor-side
  measurement) and a DC motor with a lag, against python-control's frequency response
  on a dense grid of the unit circle and its closed-loop poles.
"""
from __future__ import annotations

import math

import control
import numpy as np
import pytest

import robustdesign as rd
from robustdesign.analysis.models import PlantError, plant_member

H = 1e-3
J1, J2, C_DAMP = 1e-3, 2e-3, 0.01


def two_mass(k: float):
    """Motor angle / motor torque of two inertias coupled by a spring k and damper c."""
    s = control.tf("s")
    return (J2 * s ** 2 + C_DAMP * s + k) / (
        s * (J1 * J2 * s ** 3 + C_DAMP * (J1 + J2) * s ** 2 + k * (J1 + J2) * s))


def lead():
    s = control.tf("s")
    return rd.DiscreteController.from_control(
        control.c2d(0.89 * (1 + s / 10) / (1 + s / 100), H, "tustin"), "lead")


def reference_margins(ctrl, plant, delay):
    """PM (deg), upper GM (dB), closed-loop radius: python-control's ZOH model, its
    frequency response (as a transfer function: polynomials) on 200000 points of the
    unit circle and its closed-loop poles."""
    G = control.c2d(plant, H, "zoh") * control.tf([1], [1] + [0] * delay, H)
    Cd = control.ss(ctrl.A, ctrl.B, ctrl.C, ctrl.D, H)
    w = np.logspace(-1, np.log10(np.pi / H), 200000)[:-1]
    L = np.asarray(control.tf(Cd * G)(np.exp(1j * w * H))).ravel()
    lm = np.log(np.abs(L))
    pm = min(abs(math.degrees(np.angle(-(L[i] + lm[i] / (lm[i] - lm[i + 1]) * (L[i + 1] - L[i])))))
             for i in np.flatnonzero(lm[:-1] * lm[1:] < 0))
    gm = math.inf
    for i in np.flatnonzero(L.imag[:-1] * L.imag[1:] < 0):
        re = L.real[i] + L.imag[i] / (L.imag[i] - L.imag[i + 1]) * (L.real[i + 1] - L.real[i])
        if -1 < re < 0:
            gm = min(gm, -20 * math.log10(-re))
    radius = np.abs(control.poles(control.feedback(Cd * G, 1))).max()
    return pm, gm, radius


def test_integrator_margins_by_hand():
    """``L = g / (z (z - 1))``: unstable at g = 1 (GM = 1/g), the crossover at
    ``2 sin(theta/2) = g`` with ``PM = 90 deg - 1.5 theta``."""
    g = 0.25
    ctrl = rd.DiscreteController.from_tf([g / H], [1.0], H, "P")
    for plant in (control.tf([1], [1, 0]), control.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]]),
                  ([[0.0]], [[1.0]], [[1.0]], [[0.0]])):
        lm = rd.margins(ctrl, plant, delay=1).members[0]
        theta = 2 * math.asin(g / 2)
        assert lm.stable and lm.verified
        assert lm.gm_upper == pytest.approx(1 / g, rel=1e-6)
        assert lm.gm_upper_omega == pytest.approx(math.pi / (3 * H), rel=1e-6)
        assert lm.pm == pytest.approx(90 - 1.5 * math.degrees(theta), abs=1e-4)
        assert lm.pm_omega == pytest.approx(theta / H, rel=1e-6)
        assert lm.dm == pytest.approx(math.radians(lm.pm) / lm.pm_omega, rel=1e-9)


@pytest.mark.parametrize("k", [40.0, 50.0, 60.0])
def test_two_mass_servo_margins_match_python_control(k):
    ctrl, plant = lead(), two_mass(k)
    pm, gm, radius = reference_margins(ctrl, plant, 1)
    rep = rd.margins(ctrl, plant, delay=1)
    lm = rep.members[0]
    assert lm.stable and radius < 1 and lm.radius == pytest.approx(radius, abs=1e-9)
    assert lm.pm == pytest.approx(pm, abs=1e-3)
    assert 20 * math.log10(lm.gm_upper) == pytest.approx(gm, abs=1e-3)
    # the same model given sampled (python-control's ZOH at the controller's dt)
    disc = rd.margins(ctrl, control.c2d(plant, H, "zoh"), delay=1).members[0]
    assert disc.pm == pytest.approx(lm.pm, abs=1e-6)
    assert disc.gm_upper == pytest.approx(lm.gm_upper, rel=1e-6)
    assert rep.table().splitlines()[0] == "margins of 'lead' (L = C G z^-d, 1 loop)"


def test_dc_motor_with_lag_and_a_list_of_plants():
    s = control.tf("s")
    motors = [40 / (s * (tau * s + 1)) for tau in (0.02, 0.05)]
    ctrl = rd.DiscreteController.from_control(
        control.c2d(0.6 * (1 + s / 8) / (1 + s / 80), H, "tustin"), "lead")
    rep = rd.margins(ctrl, motors, delay=2)
    assert [m.name for m in rep.members] == ["P1", "P2"]
    for motor, lm in zip(motors, rep.members):
        pm, gm, radius = reference_margins(ctrl, motor, 2)
        assert lm.delay == 2 and lm.radius == pytest.approx(radius, abs=1e-9)
        assert lm.pm == pytest.approx(pm, abs=1e-3)
        assert 20 * math.log10(lm.gm_upper) == pytest.approx(gm, abs=1e-3)
    assert rep.worst()["pm"][0] == pytest.approx(min(m.pm for m in rep.members))


@pytest.mark.parametrize("plant, words", [
    (control.tf([[[1]], [[1]]], [[[1, 1]], [[1, 2]]]), "pass e.g. P[0, 0]"),
    ("P", "cannot use a str as a plant; pass a PlantFamily"),
    (control.c2d(control.tf([1], [1, 1]), 2 * H), "samples at dt = 0.002 s, the controller "
                                                  "at 0.001 s: pass the continuous model"),
    (control.tf([1, 0], [1, 1]), "direct feedthrough"),
    (([[0.0, 1.0]], [[1.0]], [[1.0]], [[0.0]]), "n x n, n x 1, 1 x n and 1 x 1"),
])
def test_a_plant_that_cannot_be_used_says_what_to_pass(plant, words):
    with pytest.raises(PlantError, match=words.replace("(", r"\(").replace(")", r"\)")
                       .replace("[", r"\[").replace("]", r"\]").replace(".", r"\.")):
        rd.margins(lead(), plant)


def test_delay_must_be_a_whole_number_of_samples():
    for bad in (-1, 1.5, True):
        with pytest.raises(PlantError, match="whole number of samples"):
            plant_member(control.tf([1], [1, 0]), H, bad)
