"""H-infinity and loop-shaping designs on the user's own plant (issue 16): a two-mass
servo family (k = 40 / 50 / 60 Nm/rad), each design's bound re-checked independently:
the sampled controller stabilizes every member (python-control's closed-loop poles),
the H-infinity level gamma bounds the weighted loop (SLICOT's H-infinity norm through
``control.norm``), the coprime-factor margin b(G_s, K) is at least epsilon on a grid
70 times denser than verify()'s.
"""
from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest

import robustdesign as rd
from robustdesign.design import registry
from robustdesign.design.hinf import HinfDesign, MixedSensitivitySpec
from robustdesign.design.loopshape import LoopShapeDesign
from robustdesign.design.weights import constant, high_pass, shaping

J1, J2, C_DAMP, H = 1e-3, 2e-3, 0.01, 5e-4


def two_mass(k):
    s = control.tf("s")
    return (J2 * s ** 2 + C_DAMP * s + k) / (
        s * (J1 * J2 * s ** 3 + C_DAMP * (J1 + J2) * s ** 2 + k * (J1 + J2) * s))


@pytest.fixture(scope="module")
def family():
    return rd.as_family([two_mass(k) for k in (40.0, 50.0, 60.0)], H, delay=1)


def _pair(spec):
    return {"C1": spec, "C2": dataclasses.replace(spec, target="C2")}


def _stable_on_every_member(ctrl, family):
    K = control.ss(ctrl.A, ctrl.B, ctrl.C, ctrl.D, ctrl.dt)
    for m in family:
        poles = control.poles(control.feedback(K * m.discrete[0, 0], 1))
        assert np.abs(poles).max() < 1, m.name


#: Servo weights: performance 1e-3 on the motor angle, a torque weight rising past
#: 100 rad/s, integral action from 1 rad/s, noise 1e-3, shifted 0.1 rad/s.
HINF = HinfDesign("C1", "P2", MixedSensitivitySpec(
    Wp=constant(1e-3), Wu=high_pass(1e-3, 100.0, 10.0), integral=1.0, Wn=1e-3, shift=0.1),
    reduce=False)
LOOPSHAPE = LoopShapeDesign("C1", "P2", shaping(0.3, 3.0, 10.0, 100.0), reduce=False)


def test_hinf_on_the_servo_keeps_its_gamma(family):
    res = registry.design_pair("hinf", _pair(HINF), family=family)["C1"]
    assert res.designed_for == tuple(family.names)           # the promise covers the family
    assert res.verify(family).ok
    _stable_on_every_member(res.controller, family)
    T = res.shifted_loop()
    assert control.norm(T, p="inf") <= res.gamma * (1 + 1e-6)


def test_loopshape_on_the_servo_keeps_its_coprime_margin(family):
    from robustdesign.design.loopshape import _shifted

    res = registry.design_pair("loopshape", _pair(LOOPSHAPE), family=family)["C1"]
    assert res.designed_for == tuple(family.names) and res.verify(family).ok
    _stable_on_every_member(res.controller, family)
    G, K = _shifted(res.shaped, res.shift), res.synthesis.controller
    w = np.logspace(-4, np.log10(2 / H * 1e3), 200000)
    g, k = (np.asarray(S(1j * w)).ravel() for S in (G, K))
    b = 1 / (np.sqrt(1 + np.abs(k) ** 2) * np.sqrt(1 + np.abs(g) ** 2) / np.abs(1 - g * k)).max()
    assert b >= res.synthesis.epsilon * (1 - 1e-6)
    assert 0 < res.synthesis.epsilon <= res.synthesis.epsilon_max


def test_a_design_unstable_on_one_member_is_refused(family):
    """The same loop shape with 3x the gain leaves the soft member (k = 40) unstable."""
    hot = dataclasses.replace(LOOPSHAPE, W1=shaping(0.9, 3.0, 10.0, 100.0))
    from robustdesign.design import DesignError

    with pytest.raises(DesignError,
                       match="loopshape C1: the design fails its own verification .*on P1"):
        registry.design_pair("loopshape", _pair(hot), family=family)
