"""The zero-exclusion certificate, piece by piece, against independent references.

References: ``np.linalg.det`` of the 4x4 impedance matrix at every corner
(not the continuant), the exact ZOH frequency response of ``FamilyMember``
(scipy ``expm``), finite differences and dense grids of the controller's
response, and the closed-loop poles of points drawn inside a certified box.
"""
from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

from robustdesign import DiscreteController, Plant, load_controller
from robustdesign.analysis import zero_exclusion as zx
from robustdesign.analysis.box_certificate import (BoxCertificate, find_certificate,
                                                   load_certificate)
from robustdesign.analysis.family import FamilyMember
from robustdesign.analysis.uncertainty import UncertaintyBox
from robustdesign.plant import _chain

SHIPPED = ["hinf", "lmi", "loopshape", "mu", "qft", "sliding", "tuned", "polished"]


def _c2(name):
    return load_controller(f"designs/controllers/{name}_C2.json")


def _impedance(lo_hi, s):
    """``Z(s) = M s^2 + C s + K`` of one parameter vector (order of ``PHYS``)."""
    p = lo_hi
    return (np.diag(p[:4]) * s * s + np.diag(p[4:8]) * s + _chain(*p[8:11])
            + s * _chain(*p[11:14]))


@pytest.mark.parametrize("name", ["pid", "mu", "qft", "tuned"])
def test_controller_factor_matches_its_definition_and_bounds_its_change(name, pid):
    ctrl = pid if name == "pid" else _c2(name)
    h = ctrl.dt
    for d in (1, 4):
        qf = zx.ControllerFactor(ctrl, d)
        w = np.array([0.3, 7.0, 95.0, 2500.0])
        z = np.exp(1j * w * h)
        direct = ctrl.freqresp(w) * (1 - 1 / z) * z ** -d / (1j * w) ** qf.m
        assert np.allclose(qf.values(w), direct, rtol=1e-8)
        for wc in (0.02, 3.0, 95.0, 6000.0):
            delta = 0.01 * wc
            q, qd, rq = qf.variation([wc], [delta])
            fd = (qf.values([wc * (1 + 1e-6)]) - qf.values([wc * (1 - 1e-6)])) / (2e-6 * wc)
            assert abs(fd[0] - qd[0]) <= 1e-4 * abs(qd[0]) + 1e-12
            t = np.linspace(-delta, delta, 201)
            rest = np.abs(qf.values(wc + t) - q[0] - t * qd[0]).max()
            assert rest <= rq[0]                   # the second-order bound holds on a dense grid


def test_controller_with_two_integrators_is_refused(pid):
    double = DiscreteController.from_tf([1.0, 0.0, 0.0], [1.0, -2.0, 1.0], pid.dt, "double")
    with pytest.raises(zx.CertificateError, match="2 pole"):
        zx.ControllerFactor(double, 1)


def test_corner_values_are_determinants_of_the_impedance_matrix(bench):
    """Every corner of a box: the kernel's G_0 against det(Z) and its cofactor, by numpy."""
    ctrl = _c2("mu")
    qf = zx.ControllerFactor(ctrl, 1)
    box = UncertaintyBox.from_benchmark(bench, "M2")
    cb = zx.chain_box(bench, box, 0.7, 58.35)
    w = 93.0
    s = 1j * w
    g, _ = zx.corner_arrays(qf, w, w, cb.lo, cb.hi)
    q = qf.values([w])[0]
    # the kernel's order: (z3, c4, z2, c3, z1, c2, c1), each (first, second) parameter
    pairs = [(10, 13), (3, 7), (9, 12), (2, 6), (8, 11), (1, 5), (0, 4)]
    rng = np.random.default_rng(3)
    for v in rng.choice(len(g), 40, replace=False):
        bits = [(v >> (13 - k)) & 1 for k in range(14)]
        p = cb.lo.copy()
        for (a, b), (ba, bb) in zip(pairs, zip(bits[::2], bits[1::2])):
            p[a] = cb.hi[a] if ba else cb.lo[a]
            p[b] = cb.hi[b] if bb else cb.lo[b]
        Z = _impedance(p, s)
        D, N = np.linalg.det(Z), np.linalg.det(Z[1:, 1:])
        assert g[v] == pytest.approx(bench.h * s * D + q * N, rel=1e-9)


def test_characteristic_function_is_the_sampled_loop_within_the_alias_bound(bench):
    """G_0 + E = h s D (1 + C P_d) with P_d the exact ZOH response (FamilyMember)."""
    ctrl = _c2("hinf")
    qf = zx.ControllerFactor(ctrl, 1)
    plant = Plant.from_benchmark(bench)
    m = FamilyMember.from_plant("nom", plant.linear(37.525), 1, bench.h, 1)
    p = np.array([bench.plant.Jm, bench.plant.Ja1, bench.plant.Ja2, bench.plant.Ja3,
                  bench.plant.fm, bench.plant.fa1, bench.plant.fa2, bench.plant.fa3,
                  37.525, bench.plant.k2, bench.plant.k3, bench.plant.d1, bench.plant.d2,
                  bench.plant.d3])
    for w in (1.0, 95.0, 800.0, 3000.0, 6200.0):
        s = 1j * w
        L = ctrl.freqresp([w])[0] * np.ravel(m.freqresp([w]))[0]
        exact = bench.h * s * np.linalg.det(_impedance(p, s)) * (1 + L)
        g, _ = zx.corner_arrays(qf, w, w, p, p)
        alias = zx.item_margins(qf, [w], [w], p[None], p[None])["parts"]["alias"][0]
        # the reference (expm near the double pole z = 1) is good to ~1e-8 at 1 rad/s
        assert abs(exact - g[0]) <= alias + 1e-7 * abs(exact)
        if w > 1000:                                  # where the aliases matter, the bound is
            assert abs(exact - g[0]) >= 0.05 * alias  # within a factor 20 of the truth


def test_coefficient_bounds_dominate_every_corner(bench):
    box = UncertaintyBox.from_benchmark(bench, "M2")
    cb = zx.chain_box(bench, box, 1.0, 100.0)
    aD, aN = zx.polynomials(cb.lo[None], cb.hi[None])
    assert np.all(aD >= 0) and np.all(aN >= 0)
    for w in (10.0, 90.0, 900.0):
        s = 1j * w
        for bits in itertools.islice(itertools.product((0, 1), repeat=14), 0, 16384, 997):
            p = np.where(np.array(bits) == 1, cb.hi, cb.lo)
            Z = _impedance(p, s)
            assert abs(np.linalg.det(Z)) <= np.polyval(aD[0][::-1], w)
            assert abs(np.linalg.det(Z[1:, 1:])) <= np.polyval(aN[0][::-1], w)


def test_a_box_with_a_non_positive_parameter_is_refused(bench):
    box = UncertaintyBox.from_benchmark(bench, "M2")
    with pytest.raises(zx.CertificateError, match="not certifiable at scale 2.5"):
        zx.chain_box(bench, box, 2.5, 16.7)


@pytest.fixture(scope="module")
def lightly_damped(bench, pid):
    """The gear damper down to 2 % of nominal: a sharp gear resonance."""
    box = UncertaintyBox.from_ranges({"d1": (0.02, 1.0)}, bench, "d1")
    cert, info = find_certificate(pid, box, 1.0)
    return box, cert, info


def test_lightly_damped_box_is_proven_and_every_point_inside_is_stable(bench, pid,
                                                                       lightly_damped):
    box, cert, info = lightly_damped
    assert cert is not None, info
    assert cert.check(pid, box)
    plant_pts = np.vstack([box.corners(), box.sample(24, seed=5)])
    for t in plant_pts:
        plant = Plant.from_factors(bench, "ref", box.factors(t))
        for i, k in enumerate(plant.gear.slopes):
            m = FamilyMember.from_plant("ref", plant.linear(k), i, bench.h, 1)
            assert np.abs(m.closed_loop_poles(pid)).max() < 1


def test_a_stored_certificate_round_trips_and_rejects_tampering(tmp_path, pid, lightly_damped):
    box, cert, _ = lightly_damped
    path = tmp_path / "cert.json"
    cert.save(path)
    back = load_certificate(path)
    assert back.check(pid, box).ok and back.items == cert.items
    data = json.loads(path.read_text())
    seg = data["segments"][2]
    i = len(seg["angle"]) // 2
    seg["angle"][i] += math.pi                      # that item's test now points away
    bad = BoxCertificate.from_dict(data).check(pid, box)
    assert not bad and "does not exclude zero" in bad.reason
    data = json.loads(path.read_text())
    seg = data["segments"][0]
    for k in ("w_lo", "w_hi", "splits", "angle"):
        del seg[k][3]                               # a hole in the cover
    seg["passive"] = [i - (i > 3) for i in seg["passive"] if i != 3]
    assert "segment 0" in BoxCertificate.from_dict(data).check(pid, box).reason
    # an item marked passive where the controller's Re K is not negative
    data = json.loads(path.read_text())
    seg = data["segments"][1]
    qf = zx.ControllerFactor(pid, 1)
    own = np.flatnonzero(zx.passive_margins(qf, seg["w_lo"], seg["w_hi"]) <= 0)
    assert own.size and set(seg["passive"]).isdisjoint(own.tolist())
    seg["passive"] = sorted(seg["passive"] + [int(own[0])])
    bad = BoxCertificate.from_dict(data).check(pid, box)
    assert not bad and "is not passive" in bad.reason
    seg["passive"].append(len(seg["w_lo"]))
    with pytest.raises(ValueError, match="passive item index outside"):
        BoxCertificate.from_dict(data)
    other = DiscreteController(pid.A, pid.B, pid.C * 1.001, pid.D, pid.dt, pid.name)
    assert "stale" in back.check(other, box).reason
    with pytest.raises(ValueError, match="malformed"):
        BoxCertificate.from_dict({"format": data["format"], "segments": [{}]}, "x.json")


def test_shipped_certificates_are_of_the_shipped_controllers_and_one_checks_in_full(bench):
    """Every stored certificate names its controller's digest; loopshape's (the one nearest
    its destabilizing scale) is recomputed item by item."""
    from pathlib import Path

    from robustdesign.analysis.box_certificate import controller_digest, plant_digest

    files = sorted(Path("designs/certificates").glob("*_C2_*.json.gz"))
    assert len(files) >= 3
    for f in files:
        cert = load_certificate(f)
        name, st = f.name.split("_C2_")[0], f.name.split("_C2_")[1].split(".")[0]
        assert cert.controller_digest == controller_digest(_c2(name)), f.name
        assert cert.plant_digest == plant_digest(bench, bench.control.delay_samples)
        assert cert.box == st and cert.scale > 0.8
    box = UncertaintyBox.from_benchmark(bench, "M2")
    check = load_certificate("designs/certificates/loopshape_C2_M2.json.gz").check(
        _c2("loopshape"), box)
    assert check.ok, check.reason


def test_a_certificate_proves_a_smaller_box_up_to_the_scale_that_fits(bench, pid, lightly_damped):
    box, cert, _ = lightly_damped                       # d1 in [0.02, 1] x nominal, proven
    inner = UncertaintyBox.from_ranges({"d1": (0.51, 1.0)}, bench, "inner")
    assert cert.implied_scale(inner) == pytest.approx(0.98 / 0.49)
    scale, check = cert.margin_for(pid, inner)
    assert check.ok and scale == pytest.approx(2.0) and "inner up to x2" in check.reason
    # the implied box is indeed stable: its scaled end point, by the closed-loop poles
    plant = Plant.from_factors(bench, "ref", {**{k: 1.0 for k in bench.factors("nom")},
                                               "d1": 1.0 - 2.0 * 0.49})
    for i, k in enumerate(plant.gear.slopes):
        m = FamilyMember.from_plant("ref", plant.linear(k), i, bench.h, 1)
        assert np.abs(m.closed_loop_poles(pid)).max() < 1
    other = UncertaintyBox.from_ranges({"d1": (0.51, 1.0), "k2": 0.1}, bench, "other")
    assert cert.margin_for(pid, other)[0] is None        # k2 was not in the certified box


def test_the_readme_table_of_proven_margins_is_the_shipped_certificates(bench):
    """Each row's proven M2 margin is its certificate's scale; M1's is the scale of the M1
    certificate where one is shipped, else the scale the M2 certificate implies for M1;
    the found ones are the report's (``reports/results.json``)."""
    from pathlib import Path

    lines = Path("README.md").read_text().splitlines()
    head = next(i for i, r in enumerate(lines) if r.startswith("| C2 | M2 margin proven"))
    end = next(i for i in range(head, len(lines)) if not lines[i].startswith("|"))
    def cells(r):
        return [c.strip() for c in r.strip("|").split("|")]

    col = {c: i for i, c in enumerate(cells(lines[head]))}
    report = json.loads(Path("reports/results.json").read_text())["box"]
    m1 = UncertaintyBox.from_benchmark(bench, "M1")
    seen = 0
    for row in lines[head + 2:end]:
        c = cells(row)
        name, m2, m1_cell = c[0], c[col["M2 margin proven"]], c[col["M1 margin proven"]]
        path = Path(f"designs/certificates/{name}_C2_M2.json.gz")
        if name not in SHIPPED or not path.is_file():
            continue
        cert = load_certificate(path)
        assert float(m2) == pytest.approx(cert.scale, abs=6e-4), name
        own = Path(f"designs/certificates/{name}_C2_M1.json.gz")
        m1_scale = load_certificate(own).scale if own.is_file() else cert.implied_scale(m1)
        assert float(m1_cell) == pytest.approx(m1_scale, abs=6e-3), name
        # the destabilizing scales are those the report measured
        for set_, key in (("M2", "M2 margin found"), ("M1", "M1 margin found")):
            found = report[name][set_]["margin_upper"]
            cell = c[col[key]]
            assert (cell.startswith("none") if found is None
                    else float(cell) == pytest.approx(found, abs=6e-4)), (name, set_)
        seen += 1
    assert seen >= 6


def test_a_shipped_m1_certificate_checks_and_its_box_is_stable_by_poles(bench):
    """tuned's own M1 certificate: checked in full over M1, and at every gear slope of 64
    Sobol' points and every 97th corner (43) of the box it proves (M1 x its scale) the
    closed-loop poles lie inside the unit circle (eigenvalues of the members, no zero
    exclusion)."""
    from pathlib import Path

    cert = load_certificate(Path("designs/certificates/tuned_C2_M1.json.gz"))
    ctrl, m1 = _c2("tuned"), UncertaintyBox.from_benchmark(bench, "M1")
    scale, check = cert.margin_for(ctrl, m1)
    assert check.ok and scale == cert.scale and scale > 1, check.reason
    proven = m1.scaled(scale)
    pts = np.concatenate([proven.sample(64, 2), proven.corners()[::97]])
    radii = [np.abs(m.closed_loop_poles(ctrl)).max() for p in pts for m in proven.members(p)]
    assert max(radii) < 1


@pytest.mark.parametrize("name", SHIPPED)
@pytest.mark.parametrize("set_", ["M1", "M2"])
def test_the_search_finds_no_instability_inside_a_shipped_proven_box(bench, name, set_):
    """The worst-case search (corners, 1024 Sobol' points, local maximization) over the box
    each shipped certificate proves finds its largest pole modulus below 1, confirmed by
    the member's eigenvalues (a second means beside the certificate's own check)."""
    from pathlib import Path

    from robustdesign.analysis.robust import robust_stability

    cert = load_certificate(Path(f"designs/certificates/{name}_C2_{set_}.json.gz"))
    ctrl = _c2(name)
    proven = UncertaintyBox.from_benchmark(bench, set_).scaled(cert.scale)
    w = robust_stability(ctrl, proven, margins=False, certify=False, upper=False
                         ).worst["radius"]
    assert w.confirmed and w.value < 1, (name, set_, w.value)


# -- passivity: the collocated chain, aliases included -----------------------------------

def _random_linear(bench, rng, spread=3.0):
    """The evaluator's linear model (``Plant.linear``) of a chain with every parameter of
    :data:`zx.PHYS` scaled by a log-uniform factor in [1/spread, spread] (fa's three
    frictions each on its own; ``k1`` is a gear slope so scaled)."""
    from dataclasses import replace

    names = [k for k in zx.PHYS if k != "k1"]
    f = np.exp(rng.uniform(-1, 1, 14) * np.log(spread))
    params = replace(bench.plant, **{k: getattr(bench.plant, k) * f[zx.PHYS.index(k)]
                                     for k in names})
    slope = rng.choice(bench.gear.slopes) * f[zx.PHYS.index("k1")]
    return Plant("random", params, bench.gear).linear(slope)


def test_the_zoh_sampled_chain_is_passive_at_every_frequency(bench):
    """Re(P_zoh(e^jwh) / (1 - e^-jwh)) <= 0 (step 5 of the module) for chains far outside
    the boxes: scipy's ZOH of ``Plant.linear``, evaluated by a linear solve, no sum."""
    from scipy.signal import cont2discrete

    rng = np.random.default_rng(11)
    h = bench.h
    w = np.geomspace(0.5, math.pi / h, 600)
    z = np.exp(1j * w * h)
    worst = -np.inf
    for _ in range(25):
        lin = _random_linear(bench, rng)
        Ad, Bd, Cd, _, _ = cont2discrete((lin.A, lin.B[:, :1], lin.C, np.zeros((1, 1))), h,
                                         "zoh")
        P = np.array([(Cd @ np.linalg.solve(zz * np.eye(8) - Ad, Bd))[0, 0] for zz in z])
        S = P / (1 - 1 / z)
        worst = max(worst, float(np.max(S.real / np.abs(S))))
    assert worst <= 1e-6
    assert worst > -1e-2           # the bound is tight: some frequency has Re S close to 0


def _direct_k(ctrl, w, d):
    z = np.exp(1j * w * ctrl.dt)
    return ctrl.freqresp(w) * (1 - 1 / z) * z ** -d


@pytest.mark.parametrize("name", ["pid", "hinf", "tuned", "qft"])
def test_passive_intervals_have_re_k_negative_on_dense_grids(name, pid):
    """Where ``passive_margins`` is positive, Re K < 0 at 400 points of the interval; and the
    test is not vacuous: it passes on most short intervals inside a band where Re K < 0."""
    ctrl = pid if name == "pid" else _c2(name)
    qf = zx.ControllerFactor(ctrl, 1)
    rng = np.random.default_rng(5)
    wmax = math.pi / ctrl.dt
    lo = np.exp(rng.uniform(np.log(0.1), np.log(wmax), 300))
    hi = np.minimum(lo * np.exp(rng.uniform(0.001, 0.3, 300)), wmax)
    margin = zx.passive_margins(qf, lo, hi)
    passed, deep, deep_passed = 0, 0, 0
    for a, b, m in zip(lo, hi, margin):
        K = _direct_k(ctrl, np.linspace(a, b, 400), 1)
        if m > 0:
            passed += 1
            assert K.real.max() < 0, (a, b)
        if (K.real / np.abs(K)).max() < -0.05 and b / a < 1.02:
            deep += 1
            deep_passed += m > 0
    assert passed > 30 and deep_passed >= 0.9 * deep > 0


@pytest.mark.parametrize("name", ["pid", "hinf", "lmi", "mu"])
def test_poles_cross_the_unit_circle_only_where_re_k_is_not_negative(bench, name, pid):
    """The theorem of step 5 by closed-loop eigenvalues: on random chains far outside the
    boxes, the loop gain is scaled up (and down) until a pole reaches the unit circle; the
    frequency of that pole is never one where Re K < 0."""
    ctrl = pid if name == "pid" else _c2(name)
    rng = np.random.default_rng({"pid": 1, "hinf": 2, "lmi": 3, "mu": 4}[name])
    crossings = 0
    for _ in range(6):
        m = FamilyMember.from_plant("random", _random_linear(bench, rng, spread=2.0), 0,
                                    bench.h, 1)
        radius = lambda g: np.abs(m.closed_loop_poles(ctrl, gain=g)).max()
        if radius(1.0) >= 1:
            continue
        for far in (8.0, 1 / 8.0):
            if radius(far) < 1:
                continue
            a, b = 1.0, far                       # stable at a, unstable at b
            for _ in range(50):
                mid = math.sqrt(a * b)
                a, b = (mid, b) if radius(mid) < 1 else (a, mid)
            poles = m.closed_loop_poles(ctrl, gain=b)
            top = poles[np.argmax(np.abs(poles))]
            w = abs(np.angle(top)) / bench.h
            K = _direct_k(ctrl, np.array([w]), 1)[0]
            assert K.real >= -1e-3 * abs(K), (name, far, w, K)
            crossings += 1
    assert crossings >= 3


def test_a_format_1_certificate_without_passive_items_still_checks(tmp_path, bench, pid,
                                                                  monkeypatch):
    """Found with the passivity test switched off, stored in the old format (no
    ``passive`` key): it reads and checks."""
    box = UncertaintyBox.from_ranges({"d1": (0.5, 1.0)}, bench, "d1")
    with_passive, _ = find_certificate(pid, box, 1.0)
    monkeypatch.setattr(zx, "passive_margins", lambda qf, a, b: np.full(np.size(a), -np.inf))
    cert, info = find_certificate(pid, box, 1.0)
    monkeypatch.undo()
    assert cert is not None, info
    assert not any(c.passive.any() for c in cert.covers)
    assert any(c.passive.any() for c in with_passive.covers)
    data = cert.to_dict()
    data["format"] = "robustdesign box certificate 1"
    for seg in data["segments"]:
        del seg["passive"]
    path = tmp_path / "old.json"
    path.write_text(json.dumps(data))
    old = load_certificate(path)
    assert old.check(pid, box).ok and old.items == cert.items


def test_the_certified_margin_stays_below_a_destabilizing_scale_in_the_notch_band(bench):
    """hinf's C2 lags (Re K > 0) at 96-114 rad/s, its notch.  A heavy, stiff, nearly
    undamped last mass puts the last mode there: over the box Ja3 1..1.5, k3 1..1.6, d3
    1..0.05 (nominal at one corner) the far corner is unstable.  Its destabilizing scale,
    bisected on the corner by closed-loop eigenvalues, bounds the true margin from above;
    the certified margin must lie below it (soundness) and within 10 % of it.  (x0.6 to
    x0.95 of it are proven in 2 to 7 s each.)"""
    from robustdesign.analysis.box_certificate import certified_margin

    ctrl = _c2("hinf")
    box = UncertaintyBox.from_ranges({"Ja3": (1.0, 1.5), "k3": (1.0, 1.6), "d3": (0.05, 1.0)},
                                     bench, "notch")
    far = np.array([1.0, 1.0, -1.0])              # coordinates of Ja3 1.5, k3 1.6, d3 0.05
    radius = lambda t: max(np.abs(m.closed_loop_poles(ctrl)).max()
                           for m in box.members(t * far))
    assert radius(1.0) > 1 > radius(0.0)
    a, b = 0.0, 1.0
    for _ in range(40):
        a, b = ((a + b) / 2, b) if radius((a + b) / 2) < 1 else (a, (a + b) / 2)
    m = box.members(b * far)
    crossing = [abs(np.angle(p)) / bench.h for mm in m for p in mm.closed_loop_poles(ctrl)
                if abs(p) >= 1]
    assert crossing and all(90 < w < 120 for w in crossing)          # in the notch band
    lower, cert, info = certified_margin(ctrl, box, b, steps=3, budget=20000)
    assert lower is not None and cert.check(ctrl, box), info
    assert 0.9 * b <= lower <= b
