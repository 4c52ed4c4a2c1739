"""H-infinity mixed-sensitivity design: what hinfsyn and hinf_mixsyn promise.

* the synthesis on a textbook case with a published answer: Skogestad &
  Postlethwaite, Multivariable Feedback Control, the S/KS mixed-sensitivity
  example of section 2.8 (Example 2.11 of the 1st edition, 1996; Example 2.17
  of the 2nd, 2005, whose MATLAB file is Expl2_17.m), design 1 of the
  "disturbance process" G = 200/((10s+1)(0.05s+1)^2), wP = (s/M + wb)/(s + wb A)
  with M = 1.5, wb = 10, A = 1e-4, wu = 1: gamma_min = 1.37; cross-checked
  against python-control's ``mixsyn`` (a different path: SLICOT's gamma scan
  from 1e100, no loop shift), and on a static problem solved by hand;
* the closed loop with the full-order controller meets the weighted bound
  gamma (within 1 %) on a dense grid, and does not beat gamma_opt (which would
  mean the bisection stopped early);
* the sampled loop is exactly the w-plane loop (bilinear map);
* the reduced controller's error is within the balanced-truncation bound;
* a run is deterministic; bad specs get errors naming the reason.
"""
from __future__ import annotations

import control
import numpy as np
import pytest

from robustdesign.plant import Plant
from robustdesign.analysis.family import PlantFamily
from robustdesign.design.generalized import GeneralizedPlant
from robustdesign.design.hinf import (HinfError, MixedSensitivitySpec, closed_loop,
                                      generalized_plant, hinf_mixsyn, hinfsyn)
from robustdesign.design.method import BOX_RADIUS
from robustdesign.design.weights import WeightError, constant, high_pass

#: S&P Example 2.11 (1st ed.) / 2.17 (2nd ed.), design 1: gamma_min as the book
#: prints it (2 decimals).  The book's figure was not re-read for this test; the
#: same value is confirmed independently by python-control's mixsyn below.
SP_EXAMPLE_2_11_GAMMA = 1.37


@pytest.fixture(scope="module")
def member():
    return PlantFamily.from_benchmark(sets=("nom",))["nom / k1=58.35"]


def spec(**kw):
    base = dict(Wp=constant(1.2), Wu=high_pass(0.16, 100.0, 10.0), integral=10.3,
                shift=9.35, stiffness_radius=41.65)
    base.update(kw)
    return MixedSensitivitySpec(**base)


@pytest.fixture(scope="module")
def design(member):
    return hinf_mixsyn(member, spec())


def sigma_max(sys, points):
    return np.array([np.linalg.svd(np.atleast_2d(sys(p)), compute_uv=False)[0]
                     for p in points])


def disturbance_process_sks():
    s = control.tf("s")
    g = 200 / ((10 * s + 1) * (0.05 * s + 1) ** 2)
    wp = (s / 1.5 + 10) / (s + 10 * 1e-4)
    return g, wp, control.tf(1, 1)


def test_textbook_mixed_sensitivity():
    g, wp, wu = disturbance_process_sks()
    aug = control.augw(g, wp, wu)
    P = GeneralizedPlant(aug, u=(aug.input_labels[-1],), y=(aug.output_labels[-1],))
    K, gamma_opt, gamma = hinfsyn(P, factor=1.0001)
    assert gamma_opt == pytest.approx(SP_EXAMPLE_2_11_GAMMA, abs=0.005)
    _, _, info = control.mixsyn(g, wp, wu)
    assert gamma_opt == pytest.approx(info[0], rel=2e-3)
    # augw measures e = w - G u and the controller is u = K e: S = 1 / (1 + G K);
    # the design meets its bound ||[wp S; wu K S]||_oo <= gamma on a grid
    loop = control.feedback(control.series(K, control.ss(g)), 1)
    assert np.linalg.eigvals(loop.A).real.max() < 0
    w = np.logspace(-3, 4, 3000)
    S = [1 / (1 + g(1j * x) * K(1j * x)) for x in w]
    stack = [np.hypot(abs(wp(1j * x) * s), abs(K(1j * x) * s)) for x, s in zip(w, S)]
    assert max(stack) <= gamma * 1.001
    assert max(stack) >= gamma_opt * 0.99


def test_static_problem_by_hand():
    # z = [w + u; u], y = w: with u = k y, ||z|| = sqrt((1 + k)^2 + k^2) is least at k = -1/2
    P = control.ss([[-1.0]], [[0.0, 1.0]], [[0.0], [0.0], [0.0]],
                   [[1.0, 1.0], [0.0, 1.0], [1.0, 0.0]], inputs=["w", "u"],
                   outputs=["z1", "z2", "y"])
    K, gamma_opt, _ = hinfsyn(GeneralizedPlant(P, u=("u",), y=("y",)), factor=1.0001)
    assert gamma_opt == pytest.approx(2 ** -0.5, rel=2e-3)
    assert float(control.dcgain(K)) == pytest.approx(-0.5, abs=0.02)


def test_weighted_bound_on_dense_grid(design):
    P = design.plant
    sigma = design.spec.shift
    w = np.logspace(-2, np.log10(4000.0 * 50), 4000)
    Ps = P.shifted(sigma)
    K0s = control.ss(design.K0.A + sigma * np.eye(design.K0.nstates), design.K0.B,
                     design.K0.C, design.K0.D)
    shifted = sigma_max(closed_loop(Ps, K0s), 1j * w)
    assert shifted.max() <= design.gamma * 1.01
    assert shifted.max() >= design.gamma_opt * 0.99
    unshifted = sigma_max(closed_loop(P, design.K0), 1j * w)
    assert unshifted.max() <= design.gamma * 1.01
    assert design.weighted.max() == pytest.approx(design.info["weighted peak (unshifted, grid)"])
    assert np.linalg.eigvals(closed_loop(P, design.K0).A).real.max() < -sigma * (1 - 1e-6)


def test_sampled_loop_is_the_w_plane_loop(design, member):
    """Tool position per motor-torque disturbance: sampled closed loop vs w-plane e_z/d."""
    h, omega = member.h, np.array([2.0, 20.0, 60.0, 300.0, 2000.0])
    C = design.full.freqresp(omega)
    gy, gz = member.freqresp(omega, "y", "u"), member.freqresp(omega, "z", "u")
    t_dz = 1e3 * gz / (1 + C * gy)                         # mm per Nm, d enters with u
    warped = 2 / h * np.tan(omega * h / 2)
    cl = closed_loop(design.plant, design.K0)
    from robustdesign.design.hinf.mixsyn import _spring_radii

    n_k = sum(1 for r in _spring_radii(member, design.spec) if r)
    i_d = i_z = n_k          # inputs (k.., d, v, n), outputs (e_k.., e_z, e_u)
    wp = float(control.tf(design.spec.Wp).num[0][0][-1] / control.tf(design.spec.Wp).den[0][0][-1])
    ref = np.array([complex(cl(1j * x)[i_z, i_d]) for x in warped]) / wp
    np.testing.assert_allclose(t_dz, ref, rtol=1e-6)


def test_stable_on_every_gear_slope(design):
    fam = PlantFamily.from_benchmark(sets=("nom",))
    assert max(np.abs(m.closed_loop_poles(design.controller)).max() for m in fam) < 1


def test_reduced_controller_error_within_bound(member):
    res = hinf_mixsyn(member, spec(), order=9, n_grid=50)
    assert res.controller.order == 9 and res.reduction is not None
    w = np.logspace(-2, np.log10(np.pi / member.h), 4000)
    err = np.abs(res.full.freqresp(w) - res.controller.freqresp(w)).max()
    assert 0 < err <= res.reduction.bound * (1 + 1e-9)


def test_deterministic(member):
    a = hinf_mixsyn(member, spec(stiffness_radius=0.0, shift=2.0, integral=5.0), n_grid=10)
    b = hinf_mixsyn(member, spec(stiffness_radius=0.0, shift=2.0, integral=5.0), n_grid=10)
    for M in "ABCD":
        assert np.array_equal(getattr(a.controller, M), getattr(b.controller, M))
    assert a.gamma == b.gamma


def test_bad_specs(member):
    with pytest.raises(HinfError, match="infeasible weights"):
        hinf_mixsyn(member, spec(gamma_max=1.0), n_grid=10)
    with pytest.raises(WeightError, match="Wp is unstable"):
        generalized_plant(member, spec(Wp=control.tf([1.0], [1.0, -1.0])))
    with pytest.raises(WeightError, match="Wp is not proper"):
        generalized_plant(member, spec(Wp=control.tf([1.0, 0.0], [1.0])))
    with pytest.raises(WeightError, match="biproper"):
        generalized_plant(member, spec(Wu=control.tf([1.0], [1.0, 10.0])))
    with pytest.raises(WeightError, match="not left of -shift"):
        generalized_plant(member, spec(Wp=control.tf([1.0], [1.0, 1.0])))
    with pytest.raises(WeightError, match="equals shift"):
        generalized_plant(member, spec(integral=9.35))
    with pytest.raises(WeightError, match="Wn must be a non-zero constant"):
        generalized_plant(member, spec(Wn=0.0))


@pytest.mark.parametrize("channel,dk", [(0, 20.0), (1, 0.3), (2, 0.3)])
def test_spring_channel_is_the_lft_of_a_stiffness_change(member, channel, dk):
    """Closing channel i with delta = 1 gives the plant with that spring stiffer by dk_i."""
    from dataclasses import replace

    from robustdesign import load_benchmark
    from robustdesign.analysis.family import FamilyMember
    from robustdesign.design.hinf.mixsyn import _spring_radii, channel_plant

    s = spec(stiffness_radius=dk if channel == 0 else 0.0,
             arm_stiffness=dk if channel else 0.0)
    radii = [r if i == channel else 0.0 for i, r in enumerate(_spring_radii(member, s))]
    G = channel_plant(member, radii)                       # inputs (up, vp, k), outputs (y, z, e_k)
    closed = G.feedback(_selector(), sign=1)
    bench = load_benchmark()
    p = Plant.from_benchmark(bench, "nom")
    key = ("k2", "k3")[channel - 1] if channel else None
    if key:
        p = replace(p, params=replace(p.params, **{key: getattr(p.params, key) * (1 + dk)}))
    stiff = FamilyMember.from_plant("nom", p.linear(member.k1 + (dk if not key else 0.0)),
                                    2, member.h)
    omega = np.array([1.0, 5.0, 20.0, 50.0])
    warped = 2 / member.h * np.tan(omega * member.h / 2)
    got = np.array([complex(closed(1j * w)[0, 0]) for w in warped])
    want = stiff.freqresp(omega, "y", "u")
    np.testing.assert_allclose(got, want, rtol=0.02)


def _selector():
    """Feedback matrix from outputs (y, z, e_k) to inputs (up, vp, k): k = e_k."""
    F = np.zeros((3, 3))
    F[2, 2] = 1.0
    return F


# -- the box promise of the shipped C2 -----------------------------------------------------
def test_shipped_c2_holds_on_the_weakly_damped_faces_of_the_m2_box():
    """The shipped hinf C2 on the M2 box's weakly damped face, checked afresh.

    Independent of the box search (its batched ZOH and eigenvalue path):
    every model is built by ``Plant.from_factors`` and ``FamilyMember`` and its
    loop's poles computed by :meth:`FamilyMember.closed_loop_poles`.  The
    points: every damper and friction at its lower end (0.5, the face where
    the search finds the worst loops), k1 at 0.7, 1 and 1.3, and every corner
    of the other six factors (Jm, Ja1-3, k2, k3): 192 models, every gear
    slope.  The design promises a radius at most ``BOX_RADIUS`` over the whole box.
    """
    import itertools
    from pathlib import Path

    from robustdesign import load_benchmark, load_controller
    from robustdesign.analysis.uncertainty import UncertaintyBox

    bench = load_benchmark()
    c2 = load_controller(Path(__file__).resolve().parents[1] / "designs" / "controllers"
                         / "hinf_C2.json")
    box = UncertaintyBox.from_benchmark(bench, "M2")
    lo, hi = dict(zip(box.names, box.lower)), dict(zip(box.names, box.upper))
    free = ("Jm", "Ja1", "Ja2", "Ja3", "k2", "k3")
    worst = 0.0
    for k1 in (lo["k1"], 1.0, hi["k1"]):
        for ends in itertools.product((0, 1), repeat=len(free)):
            f = {n: lo[n] for n in ("d1", "d2", "d3", "fm", "fa")}
            f.update({n: (lo, hi)[e][n] for n, e in zip(free, ends)}, k1=k1)
            for m in box.members(box.coordinates(f)):
                worst = max(worst, float(np.abs(m.closed_loop_poles(c2)).max()))
    assert 0.99 < worst <= BOX_RADIUS


def test_box_design_raises_when_no_order_holds(member):
    """A box target no design can reach: the adversarial loop gives up with the reason."""
    from robustdesign.design.hinf import HinfDesign, design_hinf

    fam = PlantFamily.from_benchmark(sets=("nom",))
    quick = HinfDesign("C1", member.name, spec(), reduce=False, box="M1", box_radius=0.99,
                       box_samples=0, box_rounds=2)
    with pytest.raises(HinfError, match="no order of the design holds on box M1"):
        design_hinf(fam, quick)


def test_box_round_check_is_an_independent_recomputation():
    """BoxRound.check recomputes the worst loop's radius; a false target fails."""
    from pathlib import Path

    from robustdesign import load_controller
    from robustdesign.design.hinf import BoxRound

    c2 = load_controller(Path(__file__).resolve().parents[1] / "designs" / "controllers"
                         / "hinf_C2.json")
    corner = {"Jm": 0.9, "Ja1": 0.7, "Ja2": 0.7, "Ja3": 0.7, "k1": 1.3, "k2": 1.3, "k3": 1.3,
              "d1": 0.5, "d2": 0.5, "d3": 0.5, "fm": 0.5, "fa": 0.5}
    rnd = BoxRound(c2.order, 0.0, 130.0, corner, "M2")
    ok, lie = rnd.check(c2, BOX_RADIUS), rnd.check(c2, 0.999)
    assert ok.ok and not lie.ok and ok.value == lie.value
    from robustdesign.analysis.robust import BoxLoop
    from robustdesign.analysis.uncertainty import UncertaintyBox

    box = UncertaintyBox.from_benchmark(set="M2")      # the search's batched path agrees
    r, _ = BoxLoop(c2, box).radii(box.coordinates(corner))
    assert ok.value == pytest.approx(r.max(), abs=1e-9)


def test_shipped_c2_holds_at_unseen_uniform_points_of_both_boxes():
    """The shipped hinf C2 at points of M1 and M2 that no design step has seen.

    Independent uniform draws (seed 7, not the design's Sobol' seeds 0 and
    1), half of them pushed onto the weakly damped end of every damper and
    friction; each model built by :meth:`UncertaintyBox.members` and its
    loop's poles computed member by member (:meth:`FamilyMember.closed_loop_poles`),
    at every gear slope.  The design promises a radius <= ``BOX_RADIUS`` over M2
    (M1 lies inside it).
    """
    from pathlib import Path

    from robustdesign import load_controller
    from robustdesign.analysis.uncertainty import UncertaintyBox

    c2 = load_controller(Path(__file__).resolve().parents[1] / "designs" / "controllers"
                         / "hinf_C2.json")
    for name in ("M1", "M2"):
        box = UncertaintyBox.from_benchmark(set=name)
        pts = box.sample(24, seed=7, method="uniform")
        damp = [box.names.index(n) for n in ("d1", "d2", "d3", "fm", "fa")]
        pts[::2, damp] = -1.0
        worst = max(float(np.abs(m.closed_loop_poles(c2)).max())
                    for p in pts for m in box.members(p))
        assert 0.9 < worst <= BOX_RADIUS, name


def test_cost_slack_keeps_the_reduced_cost_near_the_full_orders():
    """``cost_slack``: the chosen order's V_nom within the slack of the full order's.

    Judged afresh on the evaluator (not through ``cost_acceptance``); the order
    just below the chosen one must break a promise (a requirement, Ms, or
    the cost), else the chosen order was not the lowest.
    """
    from dataclasses import replace

    from robustdesign import Evaluator
    from robustdesign.design import registry
    from robustdesign.design.hinf import design_hinf
    from robustdesign.design.reduction import worst_ms

    fam = PlantFamily.from_benchmark(sets=("nom",))
    spec = replace(registry.get("hinf").defaults()["C1"], cost_slack=0.5)
    res = design_hinf(fam, spec)
    ev = Evaluator(keep_signals=False)
    full = ev.evaluate(res.full, quick=True)
    got = ev.evaluate(res.controller, quick=True)
    assert got.met and got.nom.V <= full.nom.V + 0.5
    n = res.controller.order
    assert n < res.full.order
    below = hinf_mixsyn(fam[spec.member], spec.weights, order=n - 1, n_grid=10).controller
    e = ev.evaluate(below, quick=True)
    breaks = (not e.met or e.nom.V > full.nom.V + 0.5
              or worst_ms(below, fam) > 1.1 * worst_ms(res.full, fam))
    assert breaks


def test_hinfsyn_steps_gamma_up_when_sb10ad_finds_no_controller_at_its_optimum(monkeypatch):
    """The static problem of ``hinfsyn``'s docstring (optimum 1/sqrt(2)), with SB10AD made
    to fail below gamma = 0.8 as it does on ill-conditioned D-scaled plants: the
    controller comes from the first level of the geometric steps towards the level
    where one was found (g0 = 1), and it reaches the gamma it reports."""
    import control
    import slycot

    from robustdesign.design.hinf import hinfsyn

    real = slycot.sb10ad
    tried = []

    def flaky(n, m, p, ncon, nmeas, gamma, *args, job=1, **kw):
        if job == 4:
            tried.append(gamma)
            if gamma < 0.8:
                raise ValueError("A stabilizing controller cannot be found.")
        return real(n, m, p, ncon, nmeas, gamma, *args, job=job, **kw)

    monkeypatch.setattr(slycot, "sb10ad", flaky)
    static = control.ss([[-1.0]], [[0.0, 1.0]], [[0.0], [0.0], [0.0]],
                     [[1.0, 1.0], [0.0, 1.0], [1.0, 0.0]],
                     inputs=["w", "u"], outputs=["z1", "z2", "y"])
    P = GeneralizedPlant(static, ("u",), ("y",))
    K, g_opt, g = hinfsyn(P, factor=1.0001)
    assert abs(g_opt - 2 ** -0.5) < 1e-3
    steps = [t for t in tried if 1.0001 * g_opt < t < 1.0]
    assert 0.8 <= g < 1.0 and g == steps[-1] and all(t < 0.8 for t in steps[:-1])
    # the loop it returns: at most gamma, checked on a grid by the closed loop itself
    cl = closed_loop(P, K)
    peak = max(np.linalg.svd(np.atleast_2d(control.evalfr(cl, 1j * w)), compute_uv=False)[0]
               for w in np.logspace(-3, 3, 200))
    assert peak <= g * (1 + 1e-6)
