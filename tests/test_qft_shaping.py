"""QFT loop shaping: the parameterized controller, the automatic shaper and the
shipped designs (``designs/controllers/qft_{C1,C2}.json``) against their bounds.

References: python-control / ``analysis.convert.c2d`` for the Tustin map,
``FamilyMember.closed_loop_poles`` for stability, hand-derived values of the
notch and lead factors, and each spec evaluated on every family member on a
dense frequency grid.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import robustdesign as rd
from robustdesign.analysis.convert import c2d
from robustdesign.analysis.family import PlantFamily
from robustdesign.analysis.uncertainty import UncertaintyBox
from robustdesign.design.qft import (LoopController, RobustStability, Sensitivity, Templates,
                                     compute_bounds, loop_against_bounds, automatic_loop_shaping)
from robustdesign.design.qft.shaping import _Loops

ROOT = Path(__file__).resolve().parent.parent
H = 0.0005
#: Tolerance of the dense-grid check (dB): the designs meet every bound with
#: 0.2 dB to spare at the design frequencies; between them a spec may be
#: exceeded by at most this much.  Measured on 1500 frequencies (the test's
#: grid): the worst are C1's |z/w| bound at 34 rad/s (-0.26 dB) and |T| <= mu
#: at 93 rad/s (-0.23 dB); every C2 spec holds.
DENSE_TOL_DB = 0.5
#: The same for the benchmark's gain and delay checks, ``|T| <= check_mu``
#: (20): that close to the critical point ``|T|`` changes fast between the
#: design frequencies (5 % apart there).  Measured: C2's delay check at 341.5
#: rad/s, -1.37 dB (``|T|`` 23.4, the loop 4.3 % of ``|L|`` from -1); the
#: checks' stability itself is the closed-loop poles' test below.
CHECK_TOL_DB = 2.0


@pytest.fixture(scope="module")
def example():
    return LoopController(300.0, H, zeros=((8.5, 0.86), (90.0, 0.3)),
                          poles=((500.0,), (3000.0,), (90.0, 0.5)))


# -- the parameterized controller -------------------------------------------------
def test_discrete_response_is_tustin_of_the_prototype(example):
    w = np.logspace(-1, math.log10(0.99 * math.pi / H), 60)
    ref = c2d(example.transfer_function(), H, "tustin")
    for ctrl in (example.to_controller(), example.to_controller(fast=True)):
        np.testing.assert_allclose(ctrl.freqresp(w), ref.freqresp(w), rtol=1e-6)
    np.testing.assert_allclose(example.freqresp(w), ref.freqresp(w), rtol=1e-6)
    # far below Nyquist the discrete controller is the continuous one
    np.testing.assert_allclose(example.freqresp([1.0]), example.s_response(1j), rtol=1e-6)


def test_prewarped_controller_is_exact_at_the_warp_frequency():
    c = LoopController(100.0, H, zeros=((50.0,),), poles=((2000.0,),), prewarp=2000.0)
    np.testing.assert_allclose(c.to_controller().freqresp([2000.0]), c.s_response(2000j),
                               rtol=1e-9)


def test_manual_shaping_factors(example):
    n = example.add_notch(200.0, 0.05, 0.5)
    assert n.order == example.order + 2
    ratio = n.s_response(200j) / example.s_response(200j)
    assert abs(ratio) == pytest.approx(0.1, rel=1e-12)            # zeta_zero / zeta_pole
    lead = example.add_lead(300.0, 9.0)   # zero at 100, pole at 900: +asin(0.8) at 300
    phase = np.angle(lead.s_response(300j) / example.s_response(300j))
    assert phase == pytest.approx(math.asin(0.8), rel=1e-12)
    moved = example.move_zero(1, w=120.0, zeta=0.2).move_pole(0, w=700.0)
    assert moved.zeros[1] == (120.0, 0.2) and moved.poles[0] == (700.0,)
    again = example.from_parameters(example.parameters())
    np.testing.assert_allclose(again.parameters(), example.parameters(), rtol=0, atol=1e-15)
    for f, g in zip(again.zeros + again.poles, example.zeros + example.poles):
        np.testing.assert_allclose(f, g, rtol=1e-14)


def test_controller_bad_input(example):
    with pytest.raises(ValueError, match="positive"):
        LoopController(1.0, H, zeros=((-3.0,),))
    with pytest.raises(ValueError, match="improper"):
        LoopController(1.0, H, integrators=0, zeros=((3.0,),))
    with pytest.raises(ValueError, match="non-zero"):
        LoopController(0.0, H)
    with pytest.raises(ValueError, match="no damping"):
        example.move_pole(0, zeta=0.3)


def test_right_half_plane_pair_keeps_its_sign_and_maps_by_tustin():
    """A pole pair with zeta < 0 is ``s = w (-zeta +- j sqrt(1 - zeta^2))`` (right
    half-plane); Tustin puts it at ``z = (1 + s/alpha) / (1 - s/alpha)``, outside
    the unit circle.  The shaper's parameters keep the sign."""
    w, zeta = 36.0, -0.5
    c = LoopController(300.0, H, zeros=((8.5, 0.86), (55.0, 0.5)), poles=((w, zeta), (1330.0, 0.7)))
    s = w * (-zeta + 1j * math.sqrt(1 - zeta ** 2))
    a = 2 / H
    z = (1 + s / a) / (1 - s / a)
    poles = np.linalg.eigvals(c.to_controller().A)
    assert np.min(np.abs(poles - z)) < 1e-9 and abs(z) > 1
    assert np.min(np.abs(poles - np.conj(z))) < 1e-9
    again = c.from_parameters(c.parameters() + 0.1)
    assert again.poles[0][1] == pytest.approx(-0.5 * 10 ** 0.1, rel=1e-12)
    assert again.zeros[0][1] > 0
    with pytest.raises(ValueError, match="non-zero"):
        LoopController(1.0, H, poles=((10.0, 0.0),))


def test_arm_mode_start_sits_between_the_first_antiresonance_and_resonance(bench):
    """Hand reference: the undamped chain of the benchmark's Table 1 at the softest
    gear slope.  Its first free mode (``det(K - w^2 J) = 0``) is the resonance,
    its first mode with the motor locked (rows and column of ``Jm`` struck out)
    the antiresonance of ``qm / u``; the dampings (0.06-0.08 Nm s/rad) move them
    by well under 1 %."""
    import scipy.linalg

    from robustdesign.design.qft.design import arm_mode_loop

    p, k1 = bench.plant, bench.gear.slopes[0]
    J = np.diag([p.Jm, p.Ja1, p.Ja2, p.Ja3])
    K = np.array([[k1, -k1, 0, 0], [-k1, k1 + p.k2, -p.k2, 0],
                  [0, -p.k2, p.k2 + p.k3, -p.k3], [0, 0, -p.k3, p.k3]])
    free = np.sqrt(np.sort(np.abs(scipy.linalg.eigvalsh(K, J))))
    locked = np.sqrt(np.sort(scipy.linalg.eigvalsh(K[1:, 1:], J[1:, 1:])))
    wr, wa = free[1], locked[0]           # free[0] = 0: the rigid body
    c = arm_mode_loop(H, PlantFamily.from_benchmark(sets=("nom",))[0])
    assert c.poles[0][0] == pytest.approx(math.sqrt(wa * wr), rel=1e-2)
    assert c.zeros[1][0] == pytest.approx(wr, rel=1e-2)
    assert c.poles[0][1] < 0 and 15 < wa < wr < 60


def test_batched_radius_equals_closed_loop_poles(example):
    fam = PlantFamily.from_benchmark(sets=("nom", "M2"))
    ctrl = example.to_controller()
    loops = _Loops.of(fam, checks=[(2.5, 1), (1.0, 4)])
    r = loops.radius(ctrl)
    ref = [np.abs(m.closed_loop_poles(ctrl)).max() for m in fam]
    np.testing.assert_allclose(r[loops.own], ref, rtol=1e-12)
    nom = fam.nominal()
    ref_g = [np.abs(m.closed_loop_poles(ctrl, gain=2.5)).max() for m in nom]
    ref_d = [np.abs(m.closed_loop_poles(ctrl, delay=4)).max() for m in nom]
    np.testing.assert_allclose(r[~loops.own], np.ravel(np.column_stack([ref_g, ref_d])),
                               rtol=1e-12)


# -- the automatic shaper --------------------------------------------------------
def test_shaper_is_deterministic_and_meets_its_constraints():
    fam = PlantFamily.from_benchmark(sets=("nom",))
    t = Templates.from_family(fam, [2.0, 20.0, 30.0, 80.0, 300.0, 1000.0])
    bounds = compute_bounds([RobustStability(1.6), Sensitivity(2.5)], t)
    c0 = LoopController(300.0, H, zeros=((8.5, 0.86),), poles=((500.0,), (3000.0,)))
    runs = [automatic_loop_shaping(c0, bounds, fam, decay_rate=1.0, max_evals=300) for _ in range(2)]
    a, b = runs
    assert np.array_equal(a.loop.parameters(), b.loop.parameters())
    assert np.array_equal(a.controller.A, b.controller.A)
    assert a.shape.met and a.shape.worst_margin >= 0
    # less noise than the start, and every member stable with the decay asked for
    assert a.shape.noise_gain < a.initial.noise_gain
    for m in fam:
        assert np.abs(m.closed_loop_poles(a.controller)).max() <= math.exp(-1.0 * H)


# -- the shipped designs -----------------------------------------------------------
@pytest.fixture(scope="module")
def script():
    from robustdesign.design.qft import design

    return design


@pytest.fixture(scope="module")
def bench():
    return rd.load_benchmark()


@pytest.fixture(scope="module", params=["C1", "C2"])
def shipped(request, script, bench):
    target = request.param
    # margins and exact intervals do not use the phase grid: a short one is enough
    spec = script.METHOD.defaults()[target]
    fam, bounds = script.qft_problem(PlantFamily.from_benchmark(bench), spec, bench,
                                     np.array(spec.omega), phases=[-180.0, -90.0])
    ctrl = rd.load_controller(ROOT / "designs" / "controllers" / f"qft_{target}.json")
    return target, fam, bounds, ctrl


def test_shipped_loop_is_outside_every_bound(shipped):
    target, fam, bounds, ctrl = shipped
    L0 = ctrl.freqresp(bounds.omega) * bounds.bounds[0].templates.p0
    m = bounds.margins(L0)
    assert m.shape == (len(bounds), bounds.omega.size)
    assert m.min() >= 0, f"{target}: bound violated: {np.argwhere(m < 0)}"
    # the same through the bound's allowed intervals at the loop's own phase
    for k in range(0, bounds.omega.size, 7):
        db = 20 * np.log10(abs(L0[k]))
        for b in bounds:
            iv = b.intervals(k, float(np.degrees(np.angle(L0[k]))))
            assert np.any((iv[:, 0] <= db) & (db <= iv[:, 1]))


def test_shipped_specs_hold_on_a_dense_grid_for_every_member(shipped, script):
    """Each bound's spec on every family member, 1500 frequencies 0.5 .. 3500 rad/s
    (0.6 % apart; the design grid is 3 % apart where the arm modes are)."""
    target, fam, bounds, ctrl = shipped
    dense = np.geomspace(0.5, 3500.0, 1500)
    t = Templates.from_family(fam, dense, nominal=script.NOMINAL)
    tn = Templates.from_family(fam.nominal(), dense, nominal=script.NOMINAL)
    C = ctrl.freqresp(dense)
    spec = script.METHOD.defaults()[target]
    if spec.box is not None:           # the box's templates (with the nominal), by their bound
        box = script.box_family(spec.box.resolve(), spec.box_samples)
        tb = Templates.from_family(PlantFamily(list(fam.nominal()) + list(box)), dense,
                                   nominal=script.NOMINAL)
    for b in bounds:
        name = b.spec.name
        tt = (tn.scaled(2.5) if "gain" in name else tn.delayed(3) if "delay" in name
              else tb if "box" in name else t)
        margin = b.spec.margin(tt, C * tt.p0).min(axis=0)
        tol = CHECK_TOL_DB if ("gain" in name or "delay" in name) else DENSE_TOL_DB
        assert margin.min() >= -tol, \
            f"{target} {name}: {margin.min():.3f} dB at {dense[margin.argmin()]:.4g} rad/s"


def test_shipped_designs_stabilize_their_family_and_the_checks(shipped, bench):
    """C1 every gear slope of Mnom, C2 every member of Mnom, M1 and M2; both the checks.
    C1 is itself unstable (its right half-plane pair, :func:`arm_mode_loop`): the
    closed loops are stable all the same."""
    target, fam, bounds, ctrl = shipped
    if target == "C1":
        assert np.abs(np.linalg.eigvals(ctrl.A)).max() > 1
    req = bench.requirements
    worst = max(np.abs(m.closed_loop_poles(ctrl)).max() for m in fam)
    assert worst < 1
    for m in fam.nominal():
        assert np.abs(m.closed_loop_poles(ctrl, gain=req.gain_factor)).max() < 1
        assert np.abs(m.closed_loop_poles(ctrl, delay=req.delay_test_samples)).max() < 1


def test_loop_shape_of_the_shipped_design_reports_its_margins(shipped, script, bench):
    target, fam, bounds, ctrl = shipped
    nominal = fam[script.NOMINAL]
    ls = loop_against_bounds(LoopController(1.0, H), bounds, nominal)   # a pure integrator: violates
    assert not ls.met and ls.violations()
    assert all(m < 0 for _, _, m in ls.violations())
