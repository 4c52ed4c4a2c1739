"""Mu-synthesis over a box of the user's own plant (``design.mu.cover``, ``design.mu.family``).

Two plants that are not the benchmark: the README's two-mass servo (k in 40..60 Nm/rad,
c in 0.005..0.02 Nms/rad, h = 1 ms, one sample of delay) and a first-order lag with an
integrator, ``k / (s (tau s + 1))`` with an uncertain gain and time constant (the plant
of Skogestad & Postlethwaite's sec. 7.4.3 with an integrator, h = 10 ms, one sample of
delay).  Every claim is checked by other means than the ones that made it:

* the cover: its relative errors recomputed by python-control's own ZOH (``c2d``) and
  frequency response, its weight stable and minimum phase by python-control's poles
  and zeros, and it covers a fresh uniform sample of the box, but no longer when the
  weight is scaled down by 20 %;
* the design: python-control's closed-loop poles on every corner and on 64 random box
  points, the box search ``robust_stability`` (worst radius < 1), the small-gain
  condition ``|W T| < 1`` and the robust-performance mu of a loop assembled here by
  hand from frequency responses (scalar algebra, not ``interconnect``), equal to the
  claimed bound within ``MU_RTOL``;
* bad input: a member the family lacks, a nominal that is not strictly proper, a
  member with feedthrough, NaN in a weight, a zero of the nominal on the unit circle,
  a member with an integrator the nominal lacks.
"""
from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest

import robustdesign as rd
from robustdesign.analysis import UncertaintyBox, robust_stability
from robustdesign.analysis.multilinear import MultilinearTF
from robustdesign.analysis.uncertainty import UncertaintyError
from robustdesign.design import DesignError, registry
from robustdesign.design.hinf import MixedSensitivitySpec
from robustdesign.design.mu import CoverError, MuFamilyDesign, multiplicative_cover
from robustdesign.design.mu.family import MU_RTOL
from robustdesign.design.mu.ssv import mu_upper
from robustdesign.design.weights import constant, high_pass

J1, J2, H_SERVO = 1e-3, 2e-3, 1e-3
H_LAG = 0.01


def servo(k, c):
    return control.tf([J2, c, k], [J1 * J2, c * (J1 + J2), k * (J1 + J2), 0, 0])


def lag_integrator(k, tau):
    return control.tf([k], [tau, 1.0, 0.0])


# the same plants with their structure stated, so that the box analysis can prove
SERVO_ML = MultilinearTF(num={"": [J2, 0, 0], "c": [1, 0], "k": [1]},
                         den={"": [J1 * J2, 0, 0, 0, 0], "c": [J1 + J2, 0, 0, 0],
                              "k": [J1 + J2, 0, 0]})
LAG_ML = MultilinearTF(num={"k": [1]}, den={"tau": [1, 0, 0], "": [1, 0]})


@pytest.fixture(scope="module")
def servo_box():
    return UncertaintyBox.from_model(servo, {"k": (40.0, 60.0), "c": (0.005, 0.02)},
                                     h=H_SERVO, delay=1, name="servo")


@pytest.fixture(scope="module")
def lag_box():
    return UncertaintyBox.from_model(lag_integrator, {"k": (2.0, 3.0), "tau": (0.2, 0.3)},
                                     h=H_LAG, delay=1, name="lag")


@pytest.fixture(scope="module")
def servo_family():
    return rd.as_family([servo(k, 0.01) for k in (40.0, 50.0, 60.0)], H_SERVO, delay=1)


#: The README's hinf weights for the servo: 1e-3 on 1e3 x the angle, a torque weight
#: rising past 100 rad/s, integral action from 1 rad/s, noise 1e-3, shifted 0.1 rad/s.
SERVO_WEIGHTS = MixedSensitivitySpec(Wp=constant(1e-3), Wu=high_pass(1e-3, 100.0, 10.0),
                                     integral=1.0, Wn=1e-3, shift=0.1)
LAG_WEIGHTS = MixedSensitivitySpec(Wp=constant(1e-3), Wu=high_pass(1e-2, 20.0, 10.0),
                                   integral=0.5, Wn=1e-3, shift=0.1)


@pytest.fixture(scope="module")
def servo_spec(servo_box):
    return MuFamilyDesign("C1", servo_box, SERVO_WEIGHTS, iterations=2, scale_order=1,
                          n_grid=40)


@pytest.fixture(scope="module")
def servo_pair(servo_spec, servo_family):
    specs = {"C1": servo_spec, "C2": dataclasses.replace(servo_spec, target="C2", order=10)}
    return registry.design_pair("mu", specs, family=servo_family)


@pytest.fixture(scope="module")
def lag_design(lag_box):
    family = lag_box.family(lag_box.corners())
    spec = MuFamilyDesign("C1", lag_box, LAG_WEIGHTS, cover_order=1, iterations=2, n_grid=40)
    return registry.get("mu").design(family, spec), family


# -- the cover ------------------------------------------------------------------------------
def _python_control_errors(box, cover):
    """``max_p |P_p / P0 - 1|`` with python-control's ZOH and frequency response."""
    z = np.exp(1j * cover.omega * box.h)

    def response(point):
        sys = control.c2d(box.model(point)[0], box.h, "zoh")
        return np.asarray(sys(z)).ravel() * z ** -box.delay

    p0 = response(np.zeros(box.dim))
    return np.max([np.abs(response(t) / p0 - 1) for t in cover.points], axis=0)


@pytest.mark.parametrize("which, order", [("servo", 2), ("lag", 1)])
def test_the_cover_covers_fresh_points_and_not_when_scaled_down(which, order, servo_box,
                                                                lag_box):
    box = servo_box if which == "servo" else lag_box
    cover = multiplicative_cover(box, order=order)
    # the relative errors are python-control's (where they are not at rounding level)
    again = _python_control_errors(box, cover)
    big = cover.errors > 1e-4 * cover.errors.max()
    assert np.allclose(cover.errors[big], again[big], rtol=1e-6)
    # W stable and minimum phase, and |W| >= margin * l on the whole grid
    W = cover.weight
    assert np.abs(control.poles(W)).max() < 1 and np.abs(control.zeros(W)).max() < 1
    mag = np.abs(np.asarray(W(np.exp(1j * cover.omega * box.h)))).ravel()
    assert np.all(mag >= cover.margin * cover.errors * (1 - 1e-9))
    assert cover.margin == 1.05 and cover.order == order
    # a posteriori, on points the fit never saw: covered; a 20 % smaller weight is not
    fresh = box.sample(128, seed=11, method="uniform")
    assert cover.covers(box, fresh) <= 1.0
    assert cover.scaled(0.8).covers(box, fresh) > 1.0
    assert "multiplicative input cover" in str(cover) and cover.plot() is not None


def test_the_cover_is_deterministic(lag_box):
    a, b = (multiplicative_cover(lag_box, order=1) for _ in range(2))
    assert a.gain == b.gain and np.array_equal(a.poles, b.poles)
    assert np.array_equal(a.errors, b.errors)


def test_covers_refuses_what_no_multiplicative_cover_represents():
    # the nominal (a = 1) has its zero at z = -1: P0 = 0 at Nyquist
    on_circle = UncertaintyBox.from_model(
        lambda a: control.tf([1.0, a], [1.0, -0.5, 0.06], H_LAG), {"a": (0.5, 1.5)}, h=H_LAG)
    with pytest.raises(CoverError, match="has a zero on the unit circle .* unbounded"):
        multiplicative_cover(on_circle)
    # the corner a = 0 is an integrator the nominal 1 / (s + 1) lacks
    integrator = UncertaintyBox.from_model(lambda a: control.tf([1.0], [1.0, a]),
                                           {"a": (0.0, 2.0)}, h=H_LAG)
    with pytest.raises(CoverError, match=r"a=0.* pole on the unit circle at z = 1\+0j"):
        multiplicative_cover(integrator)
    # a box of the definition is not a box of one's own plant
    with pytest.raises(CoverError, match=r"must be a ModelBox .*model_box\(\)"):
        multiplicative_cover(UncertaintyBox.from_benchmark(set="M1"))
    with pytest.raises(CoverError, match="margin must be a finite number >= 1, got nan"):
        multiplicative_cover(integrator, margin=float("nan"))


# -- the design ------------------------------------------------------------------------------
def _poles_radius(ctrl, member) -> float:
    K = control.ss(ctrl.A, ctrl.B, ctrl.C, ctrl.D, ctrl.dt)
    return float(np.abs(control.poles(control.feedback(K * member.discrete[0, 0], 1))).max())


def _hand_made_mu(res, n: int = 200) -> tuple[float, float]:
    """(robust-performance mu, max |W T|) of the loop built here by scalar algebra.

    ``u = -C y_m``, ``y_m = P (u + w_D + Wd d) + Wn n``, ``z_D = W u``,
    ``e_z = Wp 1e3 P_z (u + w_D + Wd d)``, ``e_u = Wu u`` (P_z the undelayed
    output; the own plant's ``v`` input drives nothing): with ``S = 1/(1 + C P)``
    and ``T = C P S``, the rows (z_D, e_z, e_u) and columns (w_D, d, v, n) below.
    The weights at the warped frequency, python-control's responses.
    """
    h, c, m = res.cover.h, res.controller, res.nominal
    poles = np.linalg.eigvals(m.closed_loop_matrix(c))
    w = np.unique(np.concatenate([np.logspace(np.log10(res.cover.omega[0]),
                                              np.log10(np.pi / h), n),
                                  np.abs(np.angle(poles[np.abs(poles) > 1e-6])) / h]))
    w = w[(w >= res.cover.omega[0]) & (w <= np.pi / h)]
    z = np.exp(1j * w * h)
    sw = 1j * 2 / h * np.tan(w * h / 2)
    K = np.asarray(c.to_control()(z)).ravel()
    P = m.freqresp(w)
    Pz = 1e3 * m.freqresp(w, output="z")
    Wi = np.asarray(res.cover.weight(z)).ravel()
    spec = res.spec.weights
    assert spec.Wd == 1.0 and spec.Wt is None          # the weights of this file
    Wp, Wu, Wn = (np.asarray(control.ss(x)(sw)).ravel() * np.ones_like(sw)
                  for x in (spec.Wp, spec.Wu, control.ss([], [], [], [[spec.Wn]])))
    S = 1 / (1 + K * P)
    T = K * P * S
    zero = np.zeros_like(S)
    N = np.array([[-Wi * T, -Wi * T, zero, -Wi * K * S * Wn],
                  [Wp * Pz * S, Wp * Pz * S, zero, -Wp * Pz * K * S * Wn],
                  [-Wu * T, -Wu * T, zero, -Wu * K * S * Wn]])
    structure = res.dk.plant.structure
    mu = max(mu_upper(N[:, :, i], structure).beta for i in range(w.size))
    return float(mu), float(np.abs(Wi * T).max())


def _random_points(box, n=64):
    return np.vstack([box.corners(), box.sample(n, seed=5, method="uniform")])


def test_servo_design_holds_over_the_box(servo_pair, servo_box, servo_family):
    for key, res in servo_pair.items():          # design_pair checked verify() already
        assert res.designed_for == tuple(servo_family.names)
        for t in _random_points(servo_box):
            for m in servo_box.members(t):
                assert _poles_radius(res.controller, m) < 1, (key, m.name)
        mu, rs = _hand_made_mu(res)
        assert abs(mu - res.bound.value) <= MU_RTOL * res.bound.value, key
        assert rs < 1 and abs(rs - res.robust_stability_peak) <= 1e-3 * rs
        assert res.bound.value < 1                      # robust performance, with room
    c1, c2 = servo_pair["C1"], servo_pair["C2"]
    assert c2.controller.order == 10 < c1.controller.order == c1.full.order
    assert c2.reduction is not None and c1.reduction is None
    found = robust_stability(c2.controller, servo_box, samples=64)
    assert found.stable and found.worst["radius"].value < 1
    assert "D-K iteration" in c1.table() and len(c1.plot().axes) == 2
    # proven, independently of the cover: zero exclusion on the structured servo
    proof = robust_stability(c2.controller, UncertaintyBox.from_model(
        SERVO_ML, {"k": (40.0, 60.0), "c": (0.005, 0.02)}, h=H_SERVO, delay=1, name="servo"),
        samples=16, margins=False)
    assert proof.proven, proof.table()


def test_lag_design_holds_over_the_box(lag_design, lag_box):
    res, family = lag_design
    assert res.verify(family).ok and res.designed_for == tuple(family.names)
    assert res.cover.order == 1
    for t in _random_points(lag_box):
        assert _poles_radius(res.controller, lag_box.members(t)[0]) < 1
    mu, rs = _hand_made_mu(res)
    assert abs(mu - res.bound.value) <= MU_RTOL * res.bound.value and rs < 1
    found = robust_stability(res.controller, lag_box, samples=64)
    assert found.stable and found.worst["radius"].value < 1
    proof = robust_stability(res.controller, UncertaintyBox.from_model(
        LAG_ML, {"k": (2.0, 3.0), "tau": (0.2, 0.3)}, h=H_LAG, delay=1, name="lag"),
        samples=16, margins=False)
    assert proof.proven, proof.table()


def test_a_design_off_its_cover_fails_verify(servo_pair, servo_family):
    """The controller times 20 leaves the loops unstable: verify names the corners."""
    res = servo_pair["C1"]
    bad = dataclasses.replace(res, controller=rd.DiscreteController(
        res.controller.A, res.controller.B, 20 * res.controller.C, 20 * res.controller.D,
        res.controller.dt, "x20"))
    failed = [c.name for c in bad.verify(servo_family).failures]
    assert any("box corner" in n for n in failed) and any("small gain" in n for n in failed)


# -- bad input -------------------------------------------------------------------------------
def test_a_spec_naming_a_member_the_family_lacks_is_refused(servo_spec, servo_family):
    spec = dataclasses.replace(servo_spec, member="P9")
    pair = {"C1": spec, "C2": dataclasses.replace(spec, target="C2")}
    with pytest.raises(DesignError, match="names member 'P9', which the family lacks; its "
                                          "members: 'P1', 'P2', 'P3'"):
        registry.design_pair("mu", pair, family=servo_family)
    with pytest.raises(DesignError, match="mu C1: no member 'P9'.*'P1', 'P2', 'P3'"):
        registry.get("mu").design(servo_family, spec)


def test_a_nominal_with_feedthrough_is_refused(servo_family):
    # D != 0 at the nominal: the box itself refuses it
    with pytest.raises(UncertaintyError, match="direct feedthrough"):
        UncertaintyBox.from_model(lambda a: control.tf([1.0, a], [1.0, 2.0]),
                                  {"a": (1.0, 3.0)}, h=H_SERVO)
    # D = 0 at the nominal only: the cover names the point that has it
    box = UncertaintyBox.from_model(
        lambda d: control.ss([[0.0]], [[1.0]], [[1.0]], [[d]]), {"d": (-0.1, 0.1)}, h=H_SERVO)
    spec = MuFamilyDesign("C1", box, SERVO_WEIGHTS)
    with pytest.raises(DesignError, match=r"box 'box' at d=-0\.1: the plant has direct "
                                          "feedthrough"):
        registry.get("mu").design(rd.as_family([control.tf([1.0], [1.0, 0.0])], H_SERVO),
                                  spec)


def test_nan_and_other_bad_settings_are_refused(servo_spec, servo_family, servo_box):
    nan_wu = dataclasses.replace(SERVO_WEIGHTS, Wu=control.tf([np.nan, 1.0], [1.0, 10.0]))
    with pytest.raises(DesignError, match="mu: bad weights: Wu has NaN or infinite"):
        registry.get("mu").design(servo_family, dataclasses.replace(servo_spec,
                                                                   weights=nan_wu))
    with pytest.raises(ValueError, match="cover_margin must be a finite number >= 1, got nan"):
        dataclasses.replace(servo_spec, cover_margin=float("nan"))
    with pytest.raises(ValueError, match="box must be a ModelBox"):
        MuFamilyDesign("C1", "servo", SERVO_WEIGHTS)
    arm = dataclasses.replace(SERVO_WEIGHTS, stiffness_radius=10.0)
    with pytest.raises(DesignError, match="spring channels"):
        registry.get("mu").design(servo_family, dataclasses.replace(servo_spec, weights=arm))
    other_h = rd.as_family([servo(50.0, 0.01)], 5e-4, delay=1)
    with pytest.raises(DesignError, match="the box samples at h = 0.001 s, the family at "
                                          "0.0005 s"):
        registry.get("mu").design(other_h, servo_spec)


def test_the_default_mu_specs_are_still_refused_on_a_family_of_ones_own(servo_family):
    with pytest.raises(DesignError, match="^mu: its default specs build the benchmark's "
                                          "four-mass LFT.*give MuFamilyDesign specs"):
        registry.design_pair("mu", family=servo_family)
