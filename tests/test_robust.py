"""Worst-case robust stability over boxes, against independent references.

Reference of the true margin: the closed-loop poles of the evaluator's path
(``Plant.from_factors`` -> ``FamilyMember`` -> ``closed_loop_matrix``,
scipy ``expm``), scanned on a dense grid and refined by bisection; nothing
of ``analysis.robust``'s batched code is used for it.  Every test checks
that the guaranteed (certified) lower bound never exceeds that true margin
and that the destabilizing upper bound is attained by a genuinely unstable
model.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from robustdesign import DiscreteController, Plant, load_controller
from robustdesign.analysis.certify import certify_box, subbox_test
from robustdesign.analysis.family import FamilyMember
from robustdesign.analysis.robust import BoxLoop, grid_margins, robust_stability
from robustdesign.analysis.uncertainty import UncertaintyBox
from robustdesign.analysis.margins import loop_margins

SHIPPED = Path(__file__).resolve().parent.parent / "designs" / "controllers"


def _scaled(ctrl, g):
    return DiscreteController(ctrl.A, ctrl.B, g * ctrl.C, g * ctrl.D, ctrl.dt, f"{ctrl.name} x{g}")


def _reference_radius(bench, box, t, ctrl):
    """Largest closed-loop pole modulus over the gear slopes, the evaluator's way."""
    plant = Plant.from_factors(bench, "ref", box.factors(t))
    out = 0.0
    for i, k in enumerate(plant.gear.slopes):
        m = FamilyMember.from_plant("ref", plant.linear(k), i, bench.h, 1)
        out = max(out, float(np.abs(m.closed_loop_poles(ctrl)).max()))
    return out


def _true_margin_1d(bench, box, ctrl, k_max, n=40):
    """Smallest |t| of instability on [-k_max, k_max]: dense scan, then bisection."""
    best = math.inf
    for sign in (1.0, -1.0):
        ts = np.linspace(0, k_max, n + 1)[1:]
        rad = [_reference_radius(bench, box, [sign * t], ctrl) for t in ts]
        hit = [t for t, r in zip(ts, rad) if r >= 1]
        if not hit:
            continue
        lo, hi = hit[0] - k_max / n, hit[0]
        for _ in range(25):
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if _reference_radius(bench, box, [sign * mid], ctrl) >= 1 else (mid, hi)
        best = min(best, hi)
    return best


@pytest.fixture(scope="module")
def pid_x4(pid):
    return _scaled(pid, 4.0)


def test_one_parameter_box_brackets_the_true_margin(bench, pid_x4):
    box = UncertaintyBox.from_ranges({"Jm": 0.1}, bench, "Jm")
    true = _true_margin_1d(bench, box, pid_x4, 4.0)
    assert 1.5 < true < 1.8                         # the scan finds it (Jm factor ~0.84)
    res = robust_stability(pid_x4, box, samples=32, margins=False, certify=True,
                           certify_steps=3)
    assert res.stable and res.worst["radius"].confirmed     # the unit box is stable (k > 1)
    w = res.worst["radius"]
    assert _reference_radius(bench, box, w.point, pid_x4) == pytest.approx(w.value, abs=1e-9)
    assert res.margin_upper == pytest.approx(true, rel=1e-6)
    # the guarantee never exceeds the truth, and comes within 20 % of it
    assert res.margin_lower is not None and 0.8 * true <= res.margin_lower <= true
    assert res.proven and res.certificate.check(pid_x4, box)
    print(f"1-D Jm box, PID x4: certified {res.margin_lower:.4g} <= true {true:.6g} "
          f"<= found {res.margin_upper:.6g}")


def test_two_parameter_box_brackets_the_grid_margin(bench, pid_x4):
    box = UncertaintyBox.from_ranges({"Jm": 0.1, "k1": 0.3}, bench, "Jm-k1")
    res = robust_stability(pid_x4, box, samples=64, margins=False, certify=True,
                           certify_steps=3)
    # reference: a dense grid of the scaled square [-2, 2]^2 by the evaluator's path;
    # the true margin lies below the smallest |t|_inf of an unstable grid point
    g = np.linspace(-2, 2, 21)
    unstable = [max(abs(a), abs(b)) for a in g for b in g
                if max(abs(a), abs(b)) > 1.2 and _reference_radius(bench, box, [a, b], pid_x4) >= 1]
    grid_bound = min(unstable)
    stable_below = max(max(abs(a), abs(b)) for a in g for b in g
                       if max(abs(a), abs(b)) < grid_bound - 0.2)
    assert res.margin_upper is not None and res.margin_upper <= grid_bound + 1e-9
    assert res.margin_upper >= stable_below - 0.2    # no unstable grid point that far inside
    p = res.worst["radius"]
    assert res.margin_lower is not None and 0.8 * res.margin_upper <= res.margin_lower
    assert res.margin_lower <= res.margin_upper <= grid_bound + 1e-9
    print(f"2-D Jm-k1 box, PID x4: certified {res.margin_lower:.4g}, found "
          f"{res.margin_upper:.4g}, grid {grid_bound:.3g}; worst radius {p.value:.6f}")


def test_certified_subbox_holds_only_stable_loops(bench, pid):
    """Points drawn inside a certified sub-box are stable by the reference."""
    box = UncertaintyBox.from_ranges({"k1": 0.3, "d1": 0.5}, bench)
    loop = BoxLoop(pid, box)
    k = 0.001
    status, g, omega, (dA, dB) = subbox_test(loop, -k * np.ones(2), k * np.ones(2), 4)
    assert status == "certified" and g < 1 and dA > 0 and dB > 0
    for t in box.sample(8, seed=2) * k:
        assert _reference_radius(bench, box, t, pid) < 1
    assert certify_box(loop, k, budget=4).certified


def test_unstable_center_is_reported_not_certified(bench, pid_x4):
    box = UncertaintyBox.from_ranges({"Jm": 0.1}, bench)
    loop = BoxLoop(pid_x4, box)
    status, *_ = subbox_test(loop, np.array([-1.8]), np.array([-1.7]), 4)
    assert status == "unstable"
    assert not certify_box(loop, 1.8, budget=4).certified


def test_tuned_c2_is_found_unstable_inside_the_m2_box(bench):
    """The finding on the tuned C2 shipped before the box requirement (tests/data): stable on the ten
    listed M2 models, unstable inside the box."""
    ctrl = load_controller("tests/data/overfit_tuned_C2.json")
    box = UncertaintyBox.from_benchmark(bench, "M2")
    for name in bench.model_names("M2"):
        assert _reference_radius(bench, box, box.coordinates(bench.factors(name)), ctrl) < 1
    res = robust_stability(ctrl, box, samples=128, starts=2, maxiter=15, margins=False,
                           certify=False)
    w = res.worst["radius"]
    assert not res.stable and w.value > 1 and w.confirmed
    assert box.contains(w.point, tol=1e-12)
    assert _reference_radius(bench, box, w.point, ctrl) == pytest.approx(w.value, abs=1e-9)
    assert res.margin_upper is not None and res.margin_upper < 1
    assert w.k1 == pytest.approx(w.factors["k1"] * bench.gear.slopes[w.segment])
    assert "UNSTABLE" in res.table() and res.to_dict()["stable"] is False


#: A corner of M2 (normalized) whose ray from the nominal destabilizes the shipped hinf C2
#: at about x1.387: the nearest of the 4096 corner rays, found by bisecting all of them.
#: Searching the rays of only three unstable points, the upper bound stopped at x1.744.
HINF_CORNER = [1, 1, -1, -1, 1, 1, -1, -1, -1, -1, -1, -1]


def _reference_ray_scale(bench, box, direction, ctrl, hi, iters=30):
    """Smallest s in (0, hi] with an unstable reference loop at s * direction (bisection)."""
    lo = 0.0
    assert _reference_radius(bench, box, hi * np.asarray(direction), ctrl) >= 1
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if _reference_radius(bench, box, mid * np.asarray(direction),
                                                ctrl) >= 1 else (mid, hi)
    return hi


def test_upper_bound_is_nearer_than_every_ray_checked_by_the_reference(bench):
    """hinf's C2 over M2: the destabilizing point is real (the reference poles) and no
    farther than the corner ray above (the reference's bisection); the stored
    certificate's proven scale stays below it, within 20 %."""
    from robustdesign.analysis.box_certificate import load_certificate

    ctrl = load_controller(SHIPPED / "hinf_C2.json")
    box = UncertaintyBox.from_benchmark(bench, "M2")
    res = robust_stability(ctrl, box, margins=False, certify=False)
    corner = _reference_ray_scale(bench, box, HINF_CORNER, ctrl, 2.0)
    assert 1.3 < corner < 1.45
    assert res.margin_upper is not None and res.margin_upper <= corner
    pt = res.critical_point
    assert float(np.abs(pt).max()) == pytest.approx(res.margin_upper, rel=1e-12)
    assert _reference_radius(bench, box, pt, ctrl) >= 1 - 1e-9
    assert res.critical_radius == pytest.approx(_reference_radius(bench, box, pt, ctrl),
                                                abs=1e-9)
    assert res.to_dict()["margin"]["critical_parameters"] == {
        k: round(v, 6) for k, v in box.factors(pt).items()}
    cert = load_certificate(SHIPPED.parent / "certificates" / "hinf_C2_M2.json.gz")
    scale, check = cert.margin_for(ctrl, box, bench)
    assert check and 0.8 * res.margin_upper <= scale <= res.margin_upper
    print(f"hinf C2 over M2: proven {scale:.4g}, found {res.margin_upper:.6g} "
          f"(corner ray {corner:.6g})")


def test_search_is_reproducible_for_a_seed(bench, pid):
    box = UncertaintyBox.from_ranges({"Jm": 0.1, "k1": 0.3, "d1": 0.5}, bench)
    kw = dict(samples=32, starts=2, maxiter=10, certify=False)
    a = robust_stability(pid, box, seed=7, **kw).to_dict()
    b = robust_stability(pid, box, seed=7, **kw).to_dict()
    a.pop("seconds"), b.pop("seconds")
    assert a == b


def test_margin_screen_agrees_with_loop_margins(bench, pid):
    box = UncertaintyBox.from_ranges({"k1": 0.3, "Jm": 0.1}, bench)
    loop = BoxLoop(pid, box, n_omega=3000)
    t = np.array([0.4, -0.7])
    g = loop.margins(t[None])
    for s, m in enumerate(box.members(t)):
        lm = loop_margins(pid, m)
        assert g["disk"][0, s] == pytest.approx(lm.disk_alpha, rel=2e-3)
        assert g["gain_upper"][0, s] == pytest.approx(lm.gm_upper, rel=2e-3)
        assert g["delay"][0, s] == pytest.approx(lm.dm, rel=2e-3)


@pytest.mark.parametrize("design", ["sliding", "qft"])
def test_screen_kernel_is_grid_margins_of_the_responses(bench, design):
    """The screen's compiled margins against :func:`grid_margins` of the loop responses
    formed here with numpy (partial fractions summed on the grid), on points of M2 x1.5
    (stable and unstable loops): the same crossings, the same values to rounding."""
    ctrl = load_controller(SHIPPED / f"{design}_C2.json")
    box = UncertaintyBox.from_benchmark(bench, "M2")
    loop = BoxLoop(ctrl, box, threads=1)
    pts = np.concatenate([np.zeros((1, box.dim)), 1.5 * box.sample(40, 3, "sobol")])
    _, _, poles, res = loop._sampled(pts, modal=True)
    G = np.einsum("...k,...kf->...f", res, 1.0 / (loop.zgrid - poles[..., None]))
    ref = grid_margins(loop.ctrl_resp * G * loop.zgrid ** (-loop.delay), loop.omega)
    got = loop._grid_margins(poles, res)
    for q in ("disk", "gain_upper", "gain_lower", "delay"):
        a, b = ref[q], got[q]
        assert np.array_equal(np.isfinite(a), np.isfinite(b)) and np.array_equal(a == 0, b == 0)
        fin = np.isfinite(a) & (a != 0)
        assert fin.sum() > 100
        np.testing.assert_allclose(b[fin], a[fin], rtol=1e-10)


@pytest.mark.parametrize("design", ["mu", "qft"])
def test_disk_at_the_poles_angles_is_the_sensitivity_there(bench, design):
    """The screen's disk margin at the angles of the slowest closed-loop poles, against
    ``|S - 1/2|`` formed here from the members' state-space matrices (a dense solve
    of the plant's and the controller's resolvents), on stable and unstable points."""
    ctrl = load_controller(SHIPPED / f"{design}_C2.json")
    box = UncertaintyBox.from_benchmark(bench, "M2")
    loop = BoxLoop(ctrl, box, threads=1)
    pts = np.concatenate([np.zeros((1, box.dim)), 1.5 * box.sample(8, 5, "sobol")])
    Ad, Bd, poles, res = loop._sampled(pts, modal=True)
    ev = np.linalg.eigvals(loop.structure.matrices(Ad, Bd))
    got = loop._disk_at_poles(ev, poles, res)
    upper = np.where(ev.imag > 0, np.abs(ev), 0.0)
    for i, s in np.ndindex(got.shape):
        angles = np.angle(ev[i, s][np.argsort(-upper[i, s])[:8]])
        z = np.exp(1j * np.clip(angles, 1e-6, math.pi))
        peak = 0.0
        for zk in z:
            g = np.linalg.solve(zk * np.eye(8) - Ad[i, s], Bd[i, s])[0]
            c = (ctrl.C @ np.linalg.solve(zk * np.eye(ctrl.order) - ctrl.A, ctrl.B))[0, 0]
            L = (c + ctrl.D[0, 0]) * g * zk ** (-loop.delay)
            peak = max(peak, abs(1 / (1 + L) - 0.5))
        assert got[i, s] == pytest.approx(1 / peak, rel=1e-9), (i, s)


def test_worst_margins_are_confirmed_by_loop_margins(bench, pid):
    box = UncertaintyBox.from_ranges({"k1": 0.3, "Jm": 0.1}, bench)
    res = robust_stability(pid, box, samples=16, starts=1, maxiter=10, certify=False)
    assert set(res.worst) == {"radius", "disk", "gain_upper", "gain_lower", "delay"}
    for q, w in res.worst.items():
        assert w.confirmed, q
    # the worst disk margin is no larger than the disk margin at the nominal and corners
    for t in [np.zeros(2), *box.corners()]:
        for m in box.members(t):
            assert res.worst["disk"].value <= loop_margins(pid, m).disk_alpha * (1 + 1e-3)
    rmap = res.radius_map(n=5)
    assert rmap.radius.shape == (5, 5) and {rmap.x_name, rmap.y_name} == {"k1", "Jm"}
