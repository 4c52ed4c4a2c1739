"""Structured singular value and D-K iteration against published and analytic references."""
from __future__ import annotations

import tomllib
from dataclasses import replace
from pathlib import Path

import control
import numpy as np
import pytest
from scipy.optimize import linprog

from robustdesign.design.hinf import hinfsyn
from robustdesign.design.mu import (Block, BlockStructure, MuPoint, StructureError,
                                    certificate_holds, mu_lower, mu_upper, mu_upper_lmi,
                                    perron_upper)
from robustdesign.design.mu.analysis import mu_analysis
from robustdesign.design.mu.dk import UncertainPlant, as_generalized, dk_iteration, scaled_plant
from robustdesign.design.mu.scales import ScaleFit, ScaleFitError, fit_scale

REF = tomllib.loads((Path(__file__).parent / "data" / "mu_reference.toml").read_text())


# -- one matrix -------------------------------------------------------------------------
def _ab13md_example():
    rows = [[-1 + 6j, 2 - 3j, 3 + 8j, 3 + 8j, -5 - 9j, -6 + 2j],
            [4 + 2j, -2 + 5j, -6 - 7j, -4 + 11j, 8 - 7j, 12 - 1j],
            [5 - 4j, -4 - 8j, 1 - 3j, -6 + 14j, 2 - 5j, 4 + 16j]]
    Z = np.array(rows + rows)
    s = BlockStructure([Block.real(), Block.real(), Block.complex(2), Block.complex(),
                        Block.complex()])
    return Z, s


def test_ab13md_example_of_the_slicot_documentation():
    Z, s = _ab13md_example()
    p = mu_upper(Z, s)
    assert p.beta == pytest.approx(REF["ab13md_example"]["upper"], rel=1e-9)
    assert certificate_holds(Z, s, p)
    assert not certificate_holds(Z, s, MuPoint(0.99 * p.beta, p.d, p.g))
    # the LMI (another algorithm, another solver) finds the same bound
    assert mu_upper_lmi(Z, s, rtol=1e-5) == pytest.approx(p.beta, rel=2e-4)
    # a destabilizing Delta: det(I - Z Delta / lb) = 0, lb close below the upper bound
    lb, Delta = mu_lower(Z, s)
    assert 0.98 * p.beta <= lb <= p.beta * (1 + 1e-9)
    assert abs(np.linalg.det(np.eye(6) - Z @ Delta / lb)) < 1e-8 * np.linalg.norm(Z) ** 6
    assert np.linalg.norm(Delta, 2) <= 1 + 1e-9
    assert np.all(np.isreal(np.diag(Delta)[:2]))


def _rank_one_mu(a, kinds):
    """mu of u v^T: 1 / min max|delta| s.t. sum delta_i a_i = 1 (a_i = u_i v_i).

    A linear program over (Re, Im) of the complex deltas and the real ones
    (a complex delta's modulus bounded by the circumscribed polygon of 64
    sides: the LP's value lies between mu and mu / cos(pi/64); exact when
    every block is real)."""
    nr = sum(k == "real" for k in kinds)
    nc = len(kinds) - nr
    nv = nr + 2 * nc + 1                               # deltas, then t
    A_eq, b_eq = np.zeros((2, nv)), np.array([1.0, 0.0])
    A_ub, b_ub = [], []
    i = 0
    for k, ai in zip(kinds, a):
        if k == "real":
            A_eq[:, i] = [ai.real, ai.imag]
            for sgn in (1, -1):
                row = np.zeros(nv)
                row[i], row[-1] = sgn, -1.0
                A_ub.append(row)
            i += 1
        else:                                      # (x + jy) a_i
            A_eq[:, i] = [ai.real, ai.imag]
            A_eq[:, i + 1] = [-ai.imag, ai.real]
            for th in np.linspace(0, 2 * np.pi, 64, endpoint=False):
                row = np.zeros(nv)
                row[i], row[i + 1], row[-1] = np.cos(th), np.sin(th), -1.0
                A_ub.append(row)
            i += 2
    c = np.zeros(nv)
    c[-1] = 1.0
    res = linprog(c, A_ub=np.array(A_ub), b_ub=np.zeros(len(A_ub)), A_eq=A_eq, b_eq=b_eq,
                  bounds=[(None, None)] * nv, method="highs")
    return 1.0 / res.fun


@pytest.mark.parametrize("kinds", [("complex",) * 3, ("real",) * 3,
                                   ("real", "complex", "real")])
def test_rank_one_matrices_bound_equals_mu(kinds):
    """For rank one M, the (FTD) upper bound equals mu (Young, Automatica 30, 1994;
    Chen, Fan & Nett, IEEE TAC 39, 1994); mu from a linear program."""
    rng = np.random.default_rng(3)
    u = rng.normal(size=3) + 1j * rng.normal(size=3)
    v = rng.normal(size=3) + 1j * rng.normal(size=3)
    s = BlockStructure([Block(k, 1, 1) for k in kinds])
    ref = _rank_one_mu(u * v, kinds)
    up = mu_upper(np.outer(u, v), s).beta
    exact = 1.0 if "complex" not in kinds else np.cos(np.pi / 64)   # mu in [exact ref, ref]
    lmi = mu_upper_lmi(np.outer(u, v), s, rtol=1e-5)
    assert exact * ref * (1 - 1e-4) <= lmi <= ref * (1 + 1e-4)
    # AB13MD's bound is valid but not always tight: 3.9 % above mu on the real case
    assert lmi * (1 - 1e-4) <= up <= 1.05 * ref
    if kinds[0] == "complex":
        assert up == pytest.approx(np.sum(np.abs(u * v)), rel=1e-6)   # closed form
    lb, _ = mu_lower(np.outer(u, v), s)
    assert 0.98 * exact * ref <= lb <= lmi * (1 + 1e-4)      # a local search: within 2 %


@pytest.mark.parametrize("seed", range(6))
def test_perron_scaled_bound_is_a_valid_bound_above_ab13md(seed):
    """sigma_max(D M D^-1) with Perron scales: its own (D, 0) certificate holds, it is
    never below AB13MD's bound (the optimum over the same scales, to AB13MD's
    tolerance) nor below a destabilizing Delta's lower bound, and within 25 % of
    AB13MD on these random structures (complex scalars, a full 2 x 2 block, reals)."""
    rng = np.random.default_rng(seed)
    s = BlockStructure([Block.complex(), Block.complex(2), Block.complex(), Block.real()])
    M = rng.normal(size=(5, 5)) + 1j * rng.normal(size=(5, 5))
    M[:, 1:3] *= 10.0 ** rng.uniform(-2, 2)           # badly scaled: D matters
    p = perron_upper(M, s)
    assert certificate_holds(M, s, p)
    assert not certificate_holds(M, s, MuPoint(0.99 * p.beta, p.d, p.g))
    ab = mu_upper(M, s.as_complex()).beta
    assert ab * (1 - 1e-5) <= p.beta <= 1.25 * ab
    assert mu_lower(M, s.as_complex())[0] <= p.beta * (1 + 1e-9)


def test_peak_only_analysis_has_the_full_analysis_peak():
    """A lightly damped two-mode loop with three complex scalar blocks: AB13MD only where
    the Perron bound can set the peak gives the same peak as AB13MD everywhere, and
    every point keeps a certified bound at or above AB13MD's there."""
    rng = np.random.default_rng(5)
    sysd = control.ss(control.tf([1.0], [1.0, 0.02, 1.0]) * control.tf([4.0], [1.0, 0.1, 4.0]))
    A, B, C = np.asarray(sysd.A), np.asarray(sysd.B), np.asarray(sysd.C)
    N = control.ss(A, B @ rng.normal(size=(1, 3)), rng.normal(size=(3, 1)) @ C,
                   0.1 * rng.normal(size=(3, 3)))
    s = BlockStructure([Block.complex()] * 3)
    w = np.logspace(-1, 1, 60)
    full = mu_analysis(N, s, w, lower=False, refine=True)
    quick = mu_analysis(N, s, w, lower=False, refine=True, peak_only=True)
    assert quick.peak == full.peak
    assert np.all(quick.upper >= full.upper * (1 - 1e-6))
    assert quick.certified(N)
    assert np.sum(quick.upper != full.upper) > len(w) // 2          # most points skipped


def test_repeated_real_scalar_is_the_largest_real_eigenvalue():
    """delta I: det(I - delta M) = 0 iff 1/delta is a real eigenvalue of M."""
    rng = np.random.default_rng(7)
    S = rng.normal(size=(3, 3)) + 1j * rng.normal(size=(3, 3))
    M = S @ np.diag([1.5, 0.5 + 1.2j, -0.8 - 0.9j]) @ np.linalg.inv(S)
    s = BlockStructure([Block.real("delta", repeat=3)])
    lmi = mu_upper_lmi(M, s, rtol=1e-5)
    split = mu_upper(M, s).beta                        # three independent reals
    assert 1.5 * (1 - 1e-4) <= lmi <= split * (1 + 1e-4)
    lb, _ = mu_lower(M, s)
    assert lb == pytest.approx(1.5, rel=1e-6)


def test_bad_structures():
    with pytest.raises(StructureError, match="square"):
        Block("real", 1, 2)
    with pytest.raises(StructureError, match="positive"):
        Block.complex(0)
    with pytest.raises(StructureError, match="at least one block"):
        BlockStructure([])
    with pytest.raises(StructureError, match="closes"):
        mu_upper(np.eye(3), [Block.complex(2)])


# -- S&P distillation examples -----------------------------------------------------------
def _distillation_plant(pole_wp: float):
    s = control.tf("s")
    G0 = np.array([[87.8, -86.4], [108.2, -109.6]])
    g = control.ss(1 / (75 * s + 1))
    G = control.append(g, g) * control.ss([], [], [], G0)
    wp = control.ss(0.5 * (10 * s + 1) / (10 * s + pole_wp))
    wi = control.ss((s + 0.2) / (0.5 * s + 1))
    n, Z, I2 = G.nstates, np.zeros((2, 2)), np.eye(2)
    # inputs (di, w, u), outputs (wI u, wP (G (u + di) + w), -(G (u + di) + w))
    Gs = control.ss(G.A, np.hstack([G.B, np.zeros((n, 2)), G.B]),
                    np.vstack([np.zeros((2, n)), G.C, -G.C]),
                    np.block([[Z, Z, I2], [Z, I2, Z], [Z, -I2, Z]]))
    P = control.series(Gs, control.append(control.append(wi, wi), control.append(wp, wp),
                                          control.ss([], [], [], I2)))
    return UncertainPlant(P, [Block.complex(name="input 1"), Block.complex(name="input 2")],
                          2, 2, nmeas=2, ncon=2)


OMEGA = np.logspace(-3, 3, 61)


def test_distillation_robust_performance_of_the_inverse_based_controller():
    ref = REF["distillation_rp"]
    up = _distillation_plant(1e-5)
    s = control.tf("s")
    G0inv = np.linalg.inv(np.array([[87.8, -86.4], [108.2, -109.6]]))
    k = control.ss(0.7 * (75 * s + 1) / (s + 1e-5))
    K = control.append(k, k) * control.ss([], [], [], G0inv)
    N = up.closed_loop(-K)                         # u = -K y_m with y = -(G u + w) here
    N = control.minreal(N, verbose=False)
    rp = mu_analysis(N, up.structure, OMEGA)
    assert rp.peak == pytest.approx(ref["mu_rp"], abs=ref["tolerance"])
    assert rp.lower == pytest.approx(rp.peak, rel=1e-4)
    assert rp.certified(N)
    rs = mu_analysis(N[0:2, 0:2], up.uncertainty, OMEGA, lower=False)
    assert rs.peak == pytest.approx(ref["mu_rs"], abs=ref["tolerance"])
    npf = mu_analysis(N[2:4, 2:4], [Block.complex(2)], OMEGA, lower=False)
    assert npf.peak == pytest.approx(ref["mu_np"], abs=ref["tolerance"])


def test_distillation_mu_optimal_scale_gives_the_published_mu():
    """S&P 8.12.4: the H-infinity controller for Lundstrom's fixed scale has mu = 0.974."""
    ref = REF["distillation_dk"]
    up = _distillation_plant(1e-5)
    s = control.tf("s")
    d = 2 * (0.001 * s + 1) * (s + 0.25) * (s + 0.054) / (((s + 0.67) ** 2 + 0.56 ** 2)
                                                         * (s + 0.013))
    f = ScaleFit(4, np.array(d.num[0][0]), np.array(d.den[0][0]), 0.0)
    K, g_opt, _ = hinfsyn(as_generalized(scaled_plant(up, [f, f]), 2, 2), 1.0001)
    mu = mu_analysis(up.closed_loop(K), up.structure, OMEGA, lower=False)
    assert mu.peak == pytest.approx(ref["mu_optimal_scale"], abs=1.5e-3)
    assert g_opt == pytest.approx(ref["mu_optimal_scale"], abs=1.5e-3)


@pytest.fixture(scope="module")
def distillation_dk():
    return dk_iteration(_distillation_plant(1e-5), OMEGA, iterations=3, order=4,
                        factor=1.001)


def test_distillation_dk_iteration(distillation_dk):
    ref = REF["distillation_dk"]["mu_iterations"]
    mu = distillation_dk.mu_per_iteration
    # iteration 1 (D = I) is the H-infinity design: the published figure
    assert mu[0] == pytest.approx(ref[0], rel=2e-3)
    # later iterations depend on the D fit (here: our own log-magnitude fit, not
    # MATLAB's fitfrd): within 1.5 % of the published ones, and decreasing
    assert mu[1:] == pytest.approx(ref[1:], rel=1.5e-2)
    assert distillation_dk.monotone and distillation_dk.bound == mu[-1]
    assert mu[-1] > REF["distillation_dk"]["mu_optimal_scale"]     # above the optimum
    # the K-step's achieved scaled norm, checked on the grid, is its gamma
    for step in distillation_dk.steps:
        assert step.scaled_peak <= step.gamma * 1.001
        assert step.mu.peak <= step.scaled_peak * (1 + 1e-6)    # mu <= sigma(D N D^-1)
    assert distillation_dk.verify()
    assert "best: iteration 3" in distillation_dk.table()


def test_verify_catches_a_corrupted_result(distillation_dk):
    steps = list(distillation_dk.steps)
    best = steps[distillation_dk.best]
    steps[distillation_dk.best] = replace(best, mu=replace(best.mu, upper=best.mu.upper * 0.9))
    assert not replace(distillation_dk, steps=steps).verify()
    steps[distillation_dk.best] = replace(best, K=steps[0].K * 0.3)
    assert not replace(distillation_dk, steps=steps).verify()


# -- scale fitting -------------------------------------------------------------------------
def test_fit_recovers_a_lightly_damped_scale_and_is_minimum_phase():
    w = np.logspace(-2, 2, 80)
    s = control.tf("s")
    d = 3 * (s ** 2 + 0.4 * s + 1) * (s + 2) / ((s ** 2 + 2 * s + 4) * (s + 20))
    mag = np.abs(np.array([complex(d(1j * x)) for x in w]))
    f = fit_scale(w, mag, 3)
    assert f.rms_log_error < 1e-4
    assert np.allclose(f.magnitude(w), mag, rtol=1e-3)
    assert np.all(np.roots(f.num).real < 0) and np.all(np.roots(f.den).real < 0)


def test_bad_scale_orders():
    w = np.logspace(-1, 1, 5)
    with pytest.raises(ScaleFitError, match="non-negative integer"):
        fit_scale(w, np.ones(5), -1)
    with pytest.raises(ScaleFitError, match="more than the 5 frequency points"):
        fit_scale(w, np.ones(5), 3)
    with pytest.raises(ScaleFitError, match="positive and finite"):
        fit_scale(w, -np.ones(5), 1)
    with pytest.raises(ScaleFitError, match="2 scale orders for 1"):
        from robustdesign.design.mu.dk import _example_plant
        dk_iteration(_example_plant(), w, order=[1, 2])


def test_discrete_loop_mu_equals_its_w_plane_image():
    """The bilinear map carries the unit circle onto the imaginary axis:
    mu(N(e^{j w h})) = mu(N_w(j (2/h) tan(w h / 2)))."""
    from robustdesign.design.hinf import w_plane

    rng = np.random.default_rng(1)
    A = np.diag([0.9, -0.5, 0.3]) + 0.05 * rng.normal(size=(3, 3))
    B, C, D = rng.normal(size=(3, 2)), rng.normal(size=(3, 3)), 0.1 * rng.normal(size=(3, 2))
    h, w = 0.01, np.array([1.0, 30.0, 200.0])
    s = [Block.real(), Block.complex(1, 2)]
    zd = mu_analysis(control.ss(A, B, C, D, h), s, w, lower=False)
    ww = mu_analysis(control.ss(*w_plane(A, B, C, D, h)), s, 2 / h * np.tan(w * h / 2),
                     lower=False)
    assert np.allclose(zd.upper, ww.upper, rtol=1e-6)


def test_fit_with_a_shift_keeps_poles_and_zeros_left_of_it():
    w = np.logspace(-2, 2, 60)
    mag = np.abs((1j * w + 0.1) / (1j * w + 10.0)) * 4.0   # a zero right of -shift
    f = fit_scale(w, mag, 2, shift=2.0)
    # the best fit puts the zeros on the limit -2 (the data want them at -0.1)
    assert np.all(np.roots(f.num).real <= -2.0 + 1e-6)
    assert np.all(np.roots(f.den).real <= -2.0 + 1e-6)
    assert np.isfinite(f.rms_log_error)
    assert f.magnitude(w) == pytest.approx(np.abs(np.polyval(f.num, 1j * w)
                                                  / np.polyval(f.den, 1j * w)))


def test_kept_bound_is_monotone_and_the_k_steps_beat_their_incumbents(distillation_dk):
    """What the D-K iteration guarantees (dk module docstring), on the S&P 8.12.4 run."""
    r = distillation_dk
    # the previous controller is feasible for each K-step: gamma_opt <= its norm there
    assert np.isnan(r.steps[0].incumbent_peak)
    for step in r.steps[1:]:
        assert step.gamma_opt <= step.incumbent_peak * 1.001
    assert r.k_step_monotone
    assert r.bound_per_iteration == r.mu_per_iteration          # monotone here
    assert r.monotone_note.startswith("mu upper bound non-increasing")
    # the same steps in reverse order: the raw bound rises, the kept one does not
    rev = replace(r, steps=r.steps[::-1], best=0)
    kept = rev.bound_per_iteration
    assert not rev.monotone and kept == [rev.mu_per_iteration[0]] * len(kept)
    assert rev.monotone_note.startswith("mu upper bound not monotone")
    assert "fitted rational scales" in rev.monotone_note
