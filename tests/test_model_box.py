"""A box of the user's own plant: ``UncertaintyBox.from_model`` and
``robust_stability`` on it, against a dense grid of closed-loop poles computed by
scipy and numpy on a loop built here (checked against python-control's c2d, feedback
and poles at the grid's corners), on a two-mass servo with uncertain stiffness
and damping, and against the hand value of an integrator under proportional control.
"""
from __future__ import annotations

import math
from pathlib import Path

import control
import numpy as np
import pytest

import robustdesign as rd
from robustdesign.analysis import ModelBox, UncertaintyBox, UncertaintyError, robust_stability

H = 1e-3
J1, J2 = 1e-3, 2e-3


def servo(k, c):
    """Two inertias, spring k (Nm/rad) and damper c (Nms/rad); motor angle per motor torque.

    States [theta1, theta2, omega1, omega2]: J1 w1' = u - k (t1 - t2) - c (w1 - w2),
    J2 w2' = k (t1 - t2) + c (w1 - w2).
    """
    A = [[0, 0, 1, 0], [0, 0, 0, 1], [-k / J1, k / J1, -c / J1, c / J1],
         [k / J2, -k / J2, c / J2, -c / J2]]
    return (A, [[0], [0], [1 / J1], [0]], [[1, 0, 0, 0]], [[0]])


def lead(gain=1.0):
    s = control.tf("s")
    c = rd.DiscreteController.from_control(
        control.c2d(0.89 * (1 + s / 10) / (1 + s / 100), H, "tustin"), f"lead x{gain:g}")
    return rd.DiscreteController(c.A, c.B, gain * c.C, gain * c.D, H, c.name)


def grid_radius_control(ctrl, k, c):
    """Closed-loop pole modulus at one point by python-control: ZOH plant, one-sample delay."""
    K = control.ss(ctrl.A, ctrl.B, ctrl.C, ctrl.D, H)
    z1 = control.ss(control.tf([1], [1, 0], H))         # one sample (ss: the fast product)
    G = control.c2d(control.ss(*servo(k, c)), H, "zoh") * z1
    return float(np.abs(control.poles(control.feedback(K * G, 1))).max())


def grid_radius(ctrl, ks, cs):
    """Closed-loop pole modulus on a grid, by scipy's matrix exponential (the ZOH of the
    augmented ``[[A, B], [0, 0]] h``) and numpy's eigenvalues of the loop built here:
    plant, one-sample delay ``d+ = C x``, controller on ``-d``.  Checked against
    python-control (:func:`grid_radius_control`) at the grid's corners."""
    from scipy.linalg import expm

    K, L = np.meshgrid(ks, cs, indexing="ij")
    blocks = np.zeros(K.shape + (5, 5))
    for idx in np.ndindex(K.shape):
        A, B, _, _ = servo(K[idx], L[idx])
        blocks[idx][:4, :4], blocks[idx][:4, 4:] = A, B
    E = expm(blocks * H)
    Ad, Bd = E[..., :4, :4], E[..., :4, 4:]
    Cp = np.array(servo(1.0, 1.0)[2], dtype=float)
    nk = ctrl.A.shape[0]
    n = 4 + 1 + nk
    M = np.zeros(K.shape + (n, n))
    M[..., :4, :4] = Ad
    M[..., :4, 4:5] = -Bd * ctrl.D[0, 0]
    M[..., :4, 5:] = Bd @ ctrl.C
    M[..., 4:5, :4] = Cp
    M[..., 5:, 4:5] = -ctrl.B
    M[..., 5:, 5:] = ctrl.A
    out = np.abs(np.linalg.eigvals(M)).max(-1)
    for i in (0, -1):
        for j in (0, -1):
            assert out[i, j] == pytest.approx(grid_radius_control(ctrl, ks[i], cs[j]),
                                              abs=1e-9)
    return out


@pytest.fixture(scope="module")
def box():
    return UncertaintyBox.from_model(servo, {"k": (40.0, 60.0), "c": (0.005, 0.02)}, h=H,
                                     delay=1, name="servo")


def _scaled_grid(ctrl, box, scale, n=41):
    ks = 50 + scale * 10 * np.linspace(-1, 1, n)
    cs = 0.0125 + scale * 0.0075 * np.linspace(-1, 1, n)
    return grid_radius(ctrl, ks, cs)


@pytest.mark.parametrize("gain, stable", [(1.0, True), (3.5, False)])
def test_robust_stability_over_the_servo_box_matches_a_dense_grid(box, gain, stable):
    ctrl = lead(gain)
    ks, cs = np.linspace(40, 60, 41), np.linspace(0.005, 0.02, 41)
    ref = grid_radius(ctrl, ks, cs)
    res = robust_stability(ctrl, box, samples=64, seed=1)
    w = res.worst["radius"]
    assert res.stable is stable and bool(ref.max() < 1) is stable
    assert w.confirmed and w.value == pytest.approx(ref.max(), abs=1e-6)
    i, j = np.unravel_index(np.argmax(ref), ref.shape)
    assert w.factors == pytest.approx({"k": ks[i], "c": cs[j]}, rel=1e-3)
    # the destabilizing scale: a 41 x 41 grid of the box scaled 2 % below it is stable,
    # one scaled 2 % above it is not
    k = res.margin_upper
    assert k is not None and (k < 1) is not stable
    assert _scaled_grid(ctrl, box, 0.98 * k).max() < 1 < _scaled_grid(ctrl, box, 1.02 * k).max()
    assert res.margin_lower is None and "not certified" in res.table()


def test_margins_over_the_servo_box_are_those_of_its_worst_member(box):
    """The worst disk / gain / delay margins found are loop_margins' at a box point, and
    no grid corner has a smaller upper gain margin (python-control's response)."""
    ctrl = lead()
    res = robust_stability(ctrl, box, samples=32)
    gm = res.worst["gain_upper"]
    corner = box.coordinates({"k": 60.0, "c": 0.005})
    lm = rd.margins(ctrl, box.members(corner)[0]).members[0]
    assert gm.value <= lm.gm_upper * (1 + 1e-9) and gm.confirmed
    member = box.members(gm.point)[0]
    assert rd.margins(ctrl, member).members[0].gm_upper == pytest.approx(gm.value, rel=1e-9)
    import json
    json.dumps(res.to_dict(), allow_nan=False)        # JSON-ready: no NaN


def test_integrator_box_margin_by_hand():
    """``k / s``, ``u = -y`` one sample late: ``z^2 - z + k h``, unstable from ``k h = 1``;
    k in [50, 150] about 80 at h = 0.01 is unstable from k = 100, scale 20 / 70."""
    box = UncertaintyBox.from_model(lambda k: control.tf([k], [1, 0]),
                                    {"k": (50.0, 80.0, 150.0)}, h=0.01, delay=1)
    P = rd.DiscreteController.from_tf([1.0], [1.0], 0.01, "P")
    res = robust_stability(P, box, samples=16)
    assert not res.stable and res.margin_upper == pytest.approx(2 / 7, abs=1e-7)
    ok = rd.DiscreteController.from_tf([0.5], [1.0], 0.01, "P/2")     # k h Kp <= 0.75
    res = robust_stability(ok, box, samples=16)
    assert res.stable and res.margin_upper == pytest.approx((200 - 80) / 70, abs=1e-6)


def test_two_parameter_integrator_margin_by_hand():
    """``a b / s`` as above, unstable from ``a b h = 1``: with a in [5, 12] about 8 and b in
    [5, 14] about 8, the nearest unstable point in the max-norm is on the ray to the
    (+, +) corner, ``(8 + 4 s)(8 + 6 s) = 100``: ``s = (-80 + sqrt(9856)) / 48``."""
    box = UncertaintyBox.from_model(lambda a, b: control.tf([a * b], [1, 0]),
                                    {"a": (5.0, 8.0, 12.0), "b": (5.0, 8.0, 14.0)},
                                    h=0.01, delay=1)
    P = rd.DiscreteController.from_tf([1.0], [1.0], 0.01, "P")
    res = robust_stability(P, box, samples=16, margins=False)
    assert not res.stable
    assert res.margin_upper == pytest.approx((-80 + math.sqrt(9856)) / 48, abs=1e-7)


def test_the_box_works_as_the_benchmark_boxes(box):
    assert isinstance(box, ModelBox) and box.names == ("k", "c") and box.dim == 2
    assert box.corners().tolist() == [[-1, -1], [-1, 1], [1, -1], [1, 1]]
    pts = box.sample(8, seed=3)
    assert np.array_equal(pts, box.sample(8, seed=3)) and np.all(np.abs(pts) <= 1)
    assert box.factors([1.0, -1.0]) == {"k": 60.0, "c": 0.005}
    assert box.coordinates({"k": 45.0}) == pytest.approx([-0.5, 0.0])
    m = box.members([0.0, 0.0])[0]
    assert m.name == "servo k=50 c=0.0125" and m.delay == 1 and m.h == H
    assert box.scaled(2.0)["k"].upper == 70.0
    assert len(box.family(box.corners())) == 4


@pytest.mark.parametrize("ranges, words", [
    ({"k": (60.0, 40.0)}, "empty or inverted"),
    ({"k": (40.0, 70.0, 60.0)}, "lies outside its range"),
    ({"k": "wide"}, "must be (lower, upper)"),
    ({}, "at least one uncertain parameter"),
    ({"k": (40.0, 60.0), "x": (0.0, 1.0)}, "failed"),
])
def test_bad_boxes_are_refused_with_the_reason(ranges, words):
    with pytest.raises(UncertaintyError, match=words.replace("(", r"\(").replace(")", r"\)")):
        UncertaintyBox.from_model(lambda k, c=0.01: servo(k, c), ranges, h=H)


def test_a_model_that_is_not_a_plant_is_named():
    with pytest.raises(UncertaintyError, match="the model at the nominal .k=50.: cannot use "
                                               "a str as a plant"):
        UncertaintyBox.from_model(lambda k: "plant", {"k": (40.0, 60.0)}, h=H)


# -- the arm as a plant of one's own ----------------------------------------------------
SHIPPED = Path(__file__).resolve().parents[1] / "designs" / "controllers"


def test_the_arm_as_a_model_box_gives_the_batched_radii():
    """``UncertaintyBox.model_box()``: the arm through the general path of a box of one's
    own (the model function, ZOH per model, one eigenvalue problem per point and slope)
    gives the batched benchmark path's spectral radii, at Sobol' samples and corners of
    M2, for a shipped C2; the same worst point and radius from ``robust_stability``."""
    from robustdesign.analysis.model_robust import model_radii
    from robustdesign.analysis.robust import BoxLoop

    c2 = rd.load_controller(SHIPPED / "tuned_C2.json")
    box = UncertaintyBox.from_benchmark(set="M2")
    own = box.model_box()
    assert own.names == box.names and own.n_models == 5
    pts = np.vstack([box.sample(12, seed=3), box.corners()[::1024]])
    assert own.factors(pts[0]) == box.factors(pts[0])
    np.testing.assert_allclose(model_radii(c2, own, pts), BoxLoop(c2, box).radii(pts)[0],
                               rtol=0, atol=1e-11)
    small = UncertaintyBox.from_ranges({"k1": 0.6, "Jm": 0.3, "d1": (0.3, 1.5)})
    a, b = (robust_stability(c2, x, samples=16, seed=0, margins=False, certify=False).worst[
        "radius"] for x in (small, small.model_box()))
    assert a.value == pytest.approx(b.value, abs=1e-11) and np.array_equal(a.point, b.point)
    assert a.segment == b.segment


def test_a_point_the_model_refuses_is_nan_at_every_model():
    """Past the arm's max_scale a factor turns negative: its model function refuses the
    point, and each of its five models reads NaN there (one row per point, the width
    of the nominal's, also when the only point is refused)."""
    from robustdesign.analysis.model_robust import model_radii

    box = UncertaintyBox.from_ranges({"d1": (0.3, 1.5)})
    own = box.model_box().scaled(2.0)                # d1 from 1 - 2 * 0.7 < 0
    with pytest.raises(ValueError, match="factors must be positive"):
        own.members([-1.0])
    pid = rd.reference_pid()
    r = model_radii(pid, own, np.array([[-1.0]]))
    assert r.shape == (1, 5) and np.all(np.isnan(r))
    r = model_radii(pid, own, np.array([[1.0], [-1.0]]))
    assert r.shape == (2, 5) and np.all(np.isfinite(r[0])) and np.all(np.isnan(r[1]))
