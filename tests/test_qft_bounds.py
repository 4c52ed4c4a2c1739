"""QFT bounds verified by brute force on the template points.

For each spec, at several design frequencies and random phases, random
magnitudes of ``L0`` drawn from the allowed intervals must meet the spec at
*every* template point, and magnitudes drawn from the forbidden intervals
must fail it at *some* point; the spec's closed-loop transfer is computed
here from its definition (``T = L/(1+L)`` etc. with ``L = L0 P_i / P_0``,
and for the disturbances from python-control's closed loop of the member's
state-space model), not from the bound's coefficients.
"""
from __future__ import annotations

import control
import numpy as np
import pytest

from robustdesign import reference_pid
from robustdesign.analysis.family import PlantFamily
from robustdesign.design.qft import (Bound, ControlEffort, InputDisturbance, RobustStability,
                                     Sensitivity, Templates, ToolDisturbance, allowed_magnitudes,
                                     compute_bounds)

OMEGA = np.array([3.0, 18.0, 25.0, 55.0, 300.0, 1500.0])
RNG_SEED = 5


@pytest.fixture(scope="module")
def templates():
    fam = PlantFamily.from_benchmark(sets=("nom", "M1"))
    return Templates.from_family(fam, OMEGA, nominal="nom / k1=16.7")


def brute_force(spec, t: Templates, L0: complex, k: int) -> np.ndarray:
    """|H_i| at every template point from the spec's definition (independent formulas)."""
    L = L0 * t.points[:, k] / t.p0[k]
    C = L0 / t.p0[k]
    if isinstance(spec, RobustStability):
        return np.abs(L / (1 + L))
    if isinstance(spec, Sensitivity):
        return np.abs(1 / (1 + L))
    if isinstance(spec, ControlEffort):
        return np.abs(C / (1 + L))
    ch = t.channels
    if isinstance(spec, InputDisturbance):
        return np.abs((t.points[:, k] if spec.output == "y" else ch["zu"][:, k]) / (1 + L))
    if isinstance(spec, ToolDisturbance):  # z = Pzv v + Pzu u, u = -C y, y = P u + Pyv v
        u = -C * ch["yv"][:, k] / (1 + L)
        return np.abs(ch["zv"][:, k] + ch["zu"][:, k] * u)
    raise TypeError(spec)


SPECS = [RobustStability(1.4), Sensitivity(1.8), InputDisturbance(3e-3, output="y"),
         InputDisturbance(5e-4, output="z"), ToolDisturbance(3e-3), ControlEffort(2000.0)]


def _samples(intervals, rng, n):
    """Random dB values inside the given dB intervals (infinite ends cut at +-80 dB)."""
    out = []
    for lo, hi in intervals:
        lo, hi = max(lo, -80.0), min(hi, 80.0)
        if hi > lo + 1e-6:
            span = hi - lo
            out += list(lo + span * (0.02 + 0.96 * rng.random(n)))
    return out


@pytest.mark.parametrize("spec", SPECS, ids=lambda s: s.name)
def test_bound_matches_brute_force_on_template_points(spec, templates):
    rng = np.random.default_rng(RNG_SEED)
    bound = Bound.compute(spec, templates)
    n_allowed = n_forbidden = 0
    for k in range(OMEGA.size):
        W = spec.weight_at(OMEGA)[k]
        for phase in rng.uniform(-360, 0, 12):
            allowed = bound.intervals(k, phase)
            edges = np.concatenate([[-np.inf], allowed.ravel(), [np.inf]]).reshape(-1, 2)
            forbidden = edges[edges[:, 1] > edges[:, 0]]
            for db in _samples(allowed, rng, 3):
                L0 = 10 ** (db / 20) * np.exp(1j * np.radians(phase))
                assert brute_force(spec, templates, L0, k).max() <= W * (1 + 1e-9)
                n_allowed += 1
            for db in _samples(forbidden, rng, 3):
                L0 = 10 ** (db / 20) * np.exp(1j * np.radians(phase))
                assert brute_force(spec, templates, L0, k).max() > W * (1 - 1e-9)
                n_forbidden += 1
    assert n_allowed > 50 and n_forbidden > 20   # both regions were really sampled


@pytest.mark.parametrize("spec", SPECS, ids=lambda s: s.name)
def test_bound_margin_agrees_with_brute_force(spec, templates):
    """``Bound.margin`` is the worst point's 20 log10(W / |H|)."""
    rng = np.random.default_rng(RNG_SEED + 1)
    bound = Bound.compute(spec, templates)
    L0 = 10 ** rng.uniform(-2, 2, OMEGA.size) * np.exp(1j * rng.uniform(-np.pi, np.pi, OMEGA.size))
    ref = [20 * np.log10(spec.weight_at(OMEGA)[k] / brute_force(spec, templates, L0[k], k).max())
           for k in range(OMEGA.size)]
    np.testing.assert_allclose(bound.margin(L0), ref, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("name", ["nom / k1=16.7", "M1:2 / k1=110"])
def test_disturbance_transfers_match_python_control_closed_loop(templates, name):
    """The bilinear forms of |z/w|, |z/v| and |C/(1+L)| equal the closed loop of the
    member's state-space model with the reference PID (python-control feedback)."""
    fam = PlantFamily.from_benchmark(sets=("nom", "M1"))
    m = fam[name]
    pid = reference_pid()
    C = pid.to_control()
    cl = _closed_loop(m.discrete, C)
    i = templates.names.index(name)
    L0 = pid.freqresp(OMEGA) * templates.p0
    z = np.exp(1j * OMEGA * m.h)
    ref_zw = np.abs([cl(zk)[1, 0] for zk in z])
    ref_zv = np.abs([cl(zk)[1, 1] for zk in z])
    ref_uy = np.abs([cl(zk)[2, 0] for zk in z]) / np.abs([m.discrete(zk)[0, 1] for zk in z])
    np.testing.assert_allclose(InputDisturbance(output="z").transfer(templates, L0)[i], ref_zw,
                               rtol=1e-7)
    np.testing.assert_allclose(ToolDisturbance().transfer(templates, L0)[i], ref_zv, rtol=1e-7)
    # |u / w| = |C P / (1 + L)| = |C / (1 + L)| |P|
    np.testing.assert_allclose(ControlEffort().transfer(templates, L0)[i], ref_uy, rtol=1e-7)


def _closed_loop(plant, C):
    """Closed loop with inputs (w, v), outputs (y, z, u), ``u = C(z) e``, ``e = -y``.

    State ``[x; xc]``: ``xc+ = Ac xc - Bc y``, ``u = Cc xc - Dc y`` (plant D = 0).
    """
    A, B, Cp = plant.A, plant.B, plant.C
    Ac, Bc, Cc, Dc = C.A, C.B, C.C, C.D
    n, nc = A.shape[0], Ac.shape[0]
    Bu = B[:, :1]
    Acl = np.block([[A - Bu @ Dc @ Cp[:1], Bu @ Cc], [-Bc @ Cp[:1], Ac]])
    Bcl = np.vstack([B[:, 1:], np.zeros((nc, 2))])
    Ccl = np.vstack([np.hstack([Cp, np.zeros((2, nc))]), np.hstack([-Dc @ Cp[:1], Cc])])
    return control.ss(Acl, Bcl, Ccl, np.zeros((3, 2)), plant.dt)


def test_allowed_magnitudes_brute_force():
    """Random quadratics: the intervals are exactly where every inequality holds."""
    rng = np.random.default_rng(RNG_SEED + 2)
    m = np.logspace(-3, 3, 4001)
    for _ in range(200):
        n = rng.integers(1, 5)
        a, b, c = rng.normal(size=(3, n))
        a[rng.random(n) < 0.2] = 0.0
        iv = allowed_magnitudes(a, b, c)
        ok = np.all(a[:, None] * m ** 2 + b[:, None] * m + c[:, None] >= 0, axis=0)
        inside = np.zeros(m.size, bool)
        for lo, hi in iv:
            inside |= (m >= lo) & (m <= hi)
        near_edge = np.zeros(m.size, bool)
        for e in iv.ravel():
            near_edge |= np.abs(m - e) <= 1e-9 * max(1.0, abs(e))
        assert np.array_equal(ok[~near_edge], inside[~near_edge])


def test_multivalued_bound_exists_and_intersection_is_and(templates):
    """|T| <= mu at -180 deg allows magnitudes above and below a band; a BoundSet
    allows exactly the magnitudes every one of its bounds allows."""
    bs = compute_bounds([RobustStability(1.4), Sensitivity(1.8), ControlEffort(2000.0)],
                        templates)
    b = bs.bounds[0]
    p = int(np.argmin(abs(b.phases + 180)))
    assert len(b.allowed[0][p]) == 2
    grid = np.linspace(-60, 60, 1201)
    for k in (1, 4):
        for p in range(0, b.phases.size, 15):
            def inside(iv):
                return np.array([np.any((iv[:, 0] <= g) & (g <= iv[:, 1])) for g in grid])
            both = np.logical_and.reduce([inside(x.allowed[k][p]) for x in bs.bounds])
            assert np.array_equal(inside(bs.allowed(k, p)), both)
            forb = bs.forbidden(k, p)
            assert not np.any(inside(forb) & both & ~np.isin(grid, forb.ravel()))


def test_bad_input(templates):
    with pytest.raises(ValueError, match="positive"):
        Bound.compute(Sensitivity(-1.0), templates)
    with pytest.raises(ValueError, match="one value per"):
        Bound.compute(Sensitivity([1.0, 2.0]), templates)
    with pytest.raises(ValueError, match="'y' or 'z'"):
        InputDisturbance(output="q")
    with pytest.raises(ValueError, match="at least one"):
        compute_bounds([], templates)
    bare = Templates(templates.omega, templates.points, templates.names, 0, templates.h)
    with pytest.raises(ValueError, match="lack channel"):
        Bound.compute(ToolDisturbance(), bare)
