"""H-infinity, loop-shaping, QFT, LMI and tuned designs on the user's own plant: a
two-mass servo family (k = 40 / 50 / 60 Nm/rad), each design's bound re-checked
independently: the sampled controller stabilizes every member (python-control's
closed-loop poles; for the LMI design, inside its pole region, also at the corners of
a (k, c) box),
the H-infinity level gamma bounds the weighted loop (SLICOT's H-infinity norm through
``control.norm``), the coprime-factor margin b(G_s, K) is at least epsilon on a grid
70 times denser than verify()'s, the tuned cost is python-control's step response's.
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


def test_qft_templates_and_bounds_of_the_servo_family(family):
    """QFT on the servo: each template point is a member's response over the nominal's,
    and a nominal loop value lies in the robust-stability bound's allowed intervals
    exactly when every member's ``|T| = |L / (1 + L)|``, computed from python-control's
    responses of the sampled members, is at most mu."""
    from robustdesign.design.qft import Templates
    from robustdesign.design.qft.bounds import Bound, RobustStability

    omega = np.array([5.0, 30.0, 120.0, 250.0, 400.0])
    t = Templates.from_family(family, omega, nominal="P2")
    G = np.array([np.asarray(m.discrete[0, 0](np.exp(1j * omega * H))).ravel() for m in family])
    assert t.ratio() == pytest.approx(G / G[1], rel=1e-9)
    mu = 1.3
    bound = Bound.compute(RobustStability(mu), t)
    rng = np.random.default_rng(5)
    seen = set()
    for k in range(omega.size):
        for phase, mag_db in zip(rng.uniform(-360, 0, 60), rng.uniform(-30, 30, 60)):
            L0 = 10 ** (mag_db / 20) * np.exp(1j * np.radians(phase))
            T = np.abs(L0 * G[:, k] / G[1, k] / (1 + L0 * G[:, k] / G[1, k]))
            iv = bound.intervals(k, phase)
            inside = bool(np.any((iv[:, 0] <= mag_db) & (mag_db <= iv[:, 1])))
            if abs(T.max() - mu) > 1e-6:            # away from the boundary itself
                assert inside == bool(T.max() <= mu), (k, phase, mag_db)
                seen.add(inside)
    assert seen == {True, False}                    # both sides of the bound were tried


# -- tuning on a cost of one's own ------------------------------------------------------
def _python_control_iae(ctrl, member, t_end):
    """The step IAE by python-control: the closed loop ``C G z^-1`` (unity feedback) and
    its step response; its output is the measured angle, one sample late, so the plant's
    ``y_k`` is its sample ``k + 1``; ``h sum |1 - y_k|`` over ``t_end``."""
    K = control.ss(ctrl.A, ctrl.B, ctrl.C, ctrl.D, ctrl.dt)
    T = control.feedback(K * member.discrete[0, 0], 1)
    n = int(np.ceil(t_end / member.h))
    _, y = control.step_response(T, T=np.arange(n + 1) * member.h)
    return float(member.h * np.abs(1.0 - np.ravel(y)[1:]).sum())


def _tuning_specs(budget=40):
    from robustdesign.design.structures import PID, Structure
    from robustdesign.design.tune import FamilyTuning, step_iae

    start = Structure((PID(0.89, 0.05, 0.089, 0.01),), H, "servo PID")
    spec = FamilyTuning("C1", start, step_iae(0.5), budget=budget, sigma0=0.2, popsize=8)
    return _pair(spec)


def test_tuned_on_the_servo_lowers_its_own_cost_and_keeps_every_member_stable(family):
    """CMA-ES on the worst step IAE over the three stiffnesses: the cost falls from the
    start's, python-control's step responses give the same IAE (so the cost the tuner
    optimized is the one claimed), its closed-loop poles are inside the unit circle on
    every member, and a second run is the same controller, bit for bit."""
    specs = _tuning_specs()
    pair = registry.design_pair("tuned", specs, family=family)
    for key, res in pair.items():
        assert res.cost_value < res.start_cost < 1e6 and res.evaluations == 40
        _stable_on_every_member(res.controller, family)
        ref = max(_python_control_iae(res.controller, m, 0.5) for m in family)
        assert res.cost_value == pytest.approx(ref, rel=1e-6)
        assert res.verify(family).ok and "tuned C1" in pair["C1"].table()
    again = registry.design_pair("tuned", specs, family=family)["C1"]
    assert again.controller.to_dict() == pair["C1"].controller.to_dict()


def test_tuning_on_ones_own_plant_needs_ones_own_cost(family):
    from robustdesign.design import DesignError
    from robustdesign.design.structures import PID, Structure
    from robustdesign.design.tune import FamilyTuning

    with pytest.raises(DesignError, match="give FamilyTuning specs"):
        registry.design_pair("tuned", family=family)
    s = Structure((PID(0.89, 0.05, 0.089, 0.01),), H)
    with pytest.raises(ValueError, match="cost must be a function"):
        FamilyTuning("C1", s, cost=3.0)
    with pytest.raises(ValueError, match="radius_limit"):
        FamilyTuning("C1", s, cost=len, radius_limit=1.5)
    with pytest.raises(DesignError, match="the cost gave nan .* must be finite"):
        registry.get("tuned").design(family, FamilyTuning("C1", s, cost=lambda c, f: np.nan,
                                                          budget=3))
    unstable = Structure((PID(500.0, 0.05, 5.0, 0.01),), H)
    with pytest.raises(DesignError, match="no candidate keeps every member's loop"):
        registry.design_pair("tuned", {"C1": FamilyTuning("C1", unstable, cost=len, budget=3,
                                                          sigma0=0.01),
                                       "C2": FamilyTuning("C2", unstable, cost=len, budget=3,
                                                          sigma0=0.01)}, family=family)


# -- QFT on the servo ---------------------------------------------------------------------
def _qft_servo_spec(target="C1"):
    from robustdesign.design.qft import LoopController, QFTFamilyDesign

    start = LoopController(0.9, H, integrators=0, zeros=((10.0,),), poles=((100.0,),))
    return QFTFamilyDesign(target, "P2", start, (2.0, 10.0, 30.0, 60.0, 150.0, 400.0),
                           mu=1.3, ms=2.0, max_evals=200)


def test_qft_on_the_servo_meets_its_bounds_on_every_member(family):
    """The QFT design on the servo family (templates about the middle stiffness,
    |T| <= 1.3 and |S| <= 2 at every member): python-control's frequency responses of
    the discrete controller on each member meet both at every design frequency (to the
    2-degree phase grid of the bounds: 1 %), its closed-loop poles are stable, and
    verify() holds."""
    spec = _qft_servo_spec()
    pair = registry.design_pair("qft", _pair(spec), family=family)
    res = pair["C1"]
    assert res.shape.met and res.designed_for == tuple(family.names)
    _stable_on_every_member(res.controller, family)
    K = control.ss(res.controller.A, res.controller.B, res.controller.C, res.controller.D, H)
    w = np.array(spec.omega)
    for m in family:
        L = np.ravel(control.frequency_response(K * m.discrete[0, 0], w).complex)
        assert np.all(np.abs(L / (1 + L)) <= 1.3 * 1.01), m.name
        assert np.all(np.abs(1 / (1 + L)) <= 2.0 * 1.01), m.name
    assert res.verify(family).ok


def test_qft_family_spec_refuses_bad_input(family):
    from robustdesign.design.qft import LoopController, QFTFamilyDesign

    start = LoopController(0.9, H, integrators=0, zeros=((10.0,),), poles=((100.0,),))
    with pytest.raises(ValueError, match="mu and ms must exceed 1"):
        QFTFamilyDesign("C1", "P2", start, (10.0,), mu=0.9)
    with pytest.raises(ValueError, match="start must be a LoopController"):
        QFTFamilyDesign("C1", "P2", rd.reference_pid(), (10.0,))
    with pytest.raises(ValueError, match="positive design frequencies"):
        QFTFamilyDesign("C1", "P2", start, (-1.0,))
    with pytest.raises(ValueError, match="below the Nyquist frequency"):
        registry.get("qft").design(family, QFTFamilyDesign("C1", "P2", start, (1e5,)))
    from robustdesign.design import DesignError

    with pytest.raises(DesignError, match="'P9'.*P1"):
        registry.design_pair("qft", _pair(QFTFamilyDesign("C1", "P9", start, (10.0,))),
                             family=family)


def test_single_model_designs_promise_every_member_of_ones_own_family(family):
    """Sliding mode designs on one member; on a family of one's own its C1 is promised
    stable on every member (there is no Mnom to stand for the rest), so the arm's
    weights, which leave servo members unstable (python-control's closed-loop
    poles, computed here), are refused, not returned.  (Before, its C1 promised the
    members of Mnom: none here, so nothing was checked.)"""
    from robustdesign.design import DesignError

    method = registry.get("sliding")
    spec = dataclasses.replace(method.quick(), member="P2")
    res = method.design(family, spec)
    assert res.designed_for == tuple(family.names)
    K = control.ss(res.controller.A, res.controller.B, res.controller.C, res.controller.D, H)
    unstable = [m.name for m in family
                if np.abs(control.poles(control.feedback(K * m.discrete[0, 0], 1))).max() >= 1]
    assert unstable and "P2" not in unstable          # stable on its design member only
    assert [c.ok for c in res.verify(family).checks if "spectral radius on" in c.name] == \
        [m not in unstable for m in family.names]
    with pytest.raises(DesignError, match="sliding C1: the design fails its own verification"):
        registry.design_pair("sliding", _pair(spec), family=family)


def _servo_box():
    from robustdesign.analysis import UncertaintyBox

    def servo(k, c):
        s = control.tf("s")
        return (J2 * s ** 2 + c * s + k) / (
            s * (J1 * J2 * s ** 3 + c * (J1 + J2) * s ** 2 + k * (J1 + J2) * s))

    return servo, UncertaintyBox.from_model(servo, {"k": (40.0, 60.0), "c": (0.005, 0.02)},
                                            h=H, delay=1, name="servo")


def test_lmi_fixed_order_on_the_servo_puts_every_pole_in_its_region(family):
    """The LMI design from a PID of one's own: order kept, the region ``|z| < 0.9999``
    (decay 0.2 /s) reached on every member and on every corner of the (k, c) box, by
    python-control's closed-loop poles of the ZOH-sampled servo with its one-sample
    delay; the H2 bound's Lyapunov certificates positive definite."""
    import itertools

    from robustdesign.design.lmi.design import LMIDesign
    from robustdesign.design.structures import PID, Structure

    servo, box = _servo_box()
    start = Structure((PID(0.89, 0.05, 0.089, 0.01),), H, "servo PID")
    spec = LMIDesign("C2", start.controller(start.x0), 0.9999, iters=3, boxes=(box,))
    res = registry.get("lmi").design(family, spec)
    assert res.status == "feasible" and res.controller.order == 2
    assert res.verify(family).ok
    K = control.ss(*(np.asarray(M) for M in (res.controller.A, res.controller.B,
                                             res.controller.C, res.controller.D)), H)
    delay = control.tf([1], [1, 0], H)
    for k, c in itertools.chain([(k, C_DAMP) for k in (40.0, 50.0, 60.0)],
                                itertools.product((40.0, 60.0), (0.005, 0.02))):
        G = control.c2d(servo(k, c), H, "zoh") * delay
        poles = control.poles(control.feedback(K * G, 1))
        assert np.abs(poles).max() < 0.9999, (k, c)
    assert all(v > 0 for e in res.certificate_eigenvalues() for v in e.values())


def test_lmi_spec_names_the_models_the_family_has(family):
    from robustdesign.design.lmi.design import LMIDesign
    from robustdesign.design.structures import PID, Structure

    start = Structure((PID(0.89, 0.05, 0.089, 0.01),), H)
    with pytest.raises(TypeError, match="LMIDesign.start must be a SlidingDesign or a "
                                        "DiscreteController .*got Structure"):
        LMIDesign("C1", start, 0.9995)
    with pytest.raises(TypeError, match="LMIDesign.boxes holds box requirements, box names"):
        LMIDesign("C1", start.controller(start.x0), 0.9995, boxes=(3,))
    with pytest.raises(ValueError, match="no model 'nom' in the family; its models are "
                                         "P1, P2, P3"):
        registry.get("lmi").design(family, LMIDesign("C1", start.controller(start.x0),
                                                     0.9995, models=("nom",)))


def test_sliding_mode_on_the_servo_with_weights_of_its_own(family):
    """Sliding mode on one member (P2) with weights for the servo: verified on the
    family, stable on every member (python-control), and on P2 the closed-loop poles
    python-control computes are the claimed ones, the sliding poles, the reaching pole
    and the observer's (the separation of Utkin & Young's surface and the estimator)."""
    from scipy.optimize import linear_sum_assignment

    from robustdesign.design.sliding import SlidingDesign, SlidingSpec

    weights = SlidingSpec(tool=0.01, tool_rate=0.0, integral=1.0, motor_rate=0.01,
                          reaching=0.9, measurement_noise=0.1)
    res = registry.design_pair("sliding", _pair(SlidingDesign("C1", weights, member="P2")),
                               family=family)["C1"]
    assert res.designed_for == tuple(family.names) and res.verify(family).ok
    _stable_on_every_member(res.controller, family)
    K = control.ss(res.controller.A, res.controller.B, res.controller.C, res.controller.D, H)
    poles = control.poles(control.feedback(K * family["P2"].discrete[0, 0], 1))
    claimed = res.claimed_poles
    assert len(poles) == len(claimed) == 4 + 1 + res.controller.order
    gap = np.abs(poles[:, None] - claimed[None, :])
    rows, cols = linear_sum_assignment(gap)
    assert gap[rows, cols].max() < 1e-7
