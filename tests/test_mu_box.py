"""The shipped mu C2 holds on the M2 box: closed-loop poles at the box's extreme points.

(And the shipped C1 holds the benchmark's gain and delay checks, by the same loop.)

Independent of the analysis layer: each model's linear plant
(``Plant.from_factors(...).linear``) is sampled here by the matrix
exponential of the augmented ``[[A, B], [0, 0]] h`` (ZOH, Franklin, Powell &
Workman, *Digital Control of Dynamic Systems*, 3rd ed. 1998, eq. 4.58), the
one-sample measurement delay and the controller are closed by hand
(``u = C(z) e``, ``e = -y``), and the eigenvalues of that matrix are the
closed-loop poles.  The points: every corner of the inertias and arm
springs (2^6), with the gear slope factor ``k1`` at both ends and the five
damping and friction factors all at their lower or all at their upper end
(the M2 search's worst points lie at k1 x1.3 with the dampers x0.5), at
every gear slope of the model's gear curve (``k1`` scales the whole
curve): 256 models x 5 slopes.
"""
from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import expm

from robustdesign.controller import load_controller
from robustdesign.design.method import BOX_RADIUS
from robustdesign.design.mu.four_mass import FACTORS, box_factors
from robustdesign.evaluation.checks import linearized_radii
from robustdesign.plant import Plant

SHIPPED = Path(__file__).resolve().parents[1] / "designs" / "controllers" / "mu_C2.json"
CORNER_FACTORS = ("Jm", "Ja1", "Ja2", "Ja3", "k2", "k3")
DAMPING = ("d1", "d2", "d3", "fm", "fa")


def _radius(lin, ctrl, h: float, gain: float = 1.0, delay: int = 1) -> float:
    """Spectral radius of the sampled loop, built from the continuous model by hand.

    ``gain`` multiplies the controller's output, ``delay`` samples delay the
    motor angle (a shift register ``s_1 .. s_delay``, the controller sees ``-s_delay``).
    """
    n = lin.A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = lin.A, lin.B[:, 0]
    E = expm(M * h)
    Ad, Bd = E[:n, :n], gain * E[:n, n:]
    Ac, Bc, Cc, Dc = (np.atleast_2d(np.asarray(X, float)) for X in
                      (ctrl.A, ctrl.B, ctrl.C, ctrl.D))
    nc, d = Ac.shape[0], delay
    L = np.zeros((n + d + nc, n + d + nc))
    last = n + d - 1                                 # the delayed motor angle s_delay
    L[:n, :n] = Ad                                   # x+ = Ad x + Bd u,  u = Cc xc + Dc e
    L[:n, last:last + 1] = -Bd @ Dc                  # e = -s_delay
    L[:n, n + d:] = Bd @ Cc
    L[n, :n] = lin.C[0]                              # s_1+ = y = motor angle
    for i in range(1, d):
        L[n + i, n + i - 1] = 1.0                    # s_{i+1}+ = s_i
    L[n + d:, last:last + 1] = -Bc                   # xc+ = Ac xc + Bc e
    L[n + d:, n + d:] = Ac
    return float(np.abs(np.linalg.eigvals(L)).max())


def _points(bench, set_name: str = "M2"):
    box = {f.name: f for f in box_factors(bench, set_name)}
    for corner in itertools.product((0, 1), repeat=len(CORNER_FACTORS) + 2):
        f = dict.fromkeys(FACTORS, 1.0)
        for name, end in zip(CORNER_FACTORS + ("k1",), corner):
            f[name] = (box[name].lower, box[name].upper)[end]
        for name in DAMPING:
            f[name] = (box[name].lower, box[name].upper)[corner[-1]]
        yield f


@pytest.fixture(scope="module")
def shipped():
    if not SHIPPED.exists():
        pytest.skip("mu_C2.json is not shipped")
    return load_controller(SHIPPED)


def test_hand_built_loop_agrees_with_the_evaluator(bench, shipped):
    """The reference of this file against the evaluator's radius at two extreme points."""
    pts = list(_points(bench))
    for f in (pts[0], pts[-1]):
        plant = Plant.from_factors(bench, "point", f)
        ours = [_radius(plant.linear(k), shipped, bench.h) for k in plant.gear.slopes]
        theirs = [r for _, r in linearized_radii(plant, shipped, bench.h)]
        assert ours == pytest.approx(theirs, abs=1e-9)


def test_shipped_c2_is_stable_with_margin_at_the_box_extremes(bench, shipped):
    plants = [Plant.from_factors(bench, "point", f) for f in _points(bench)]
    worst = max((_radius(p.linear(k), shipped, bench.h), k) for p in plants
                for k in p.gear.slopes)        # the slopes of the model's (scaled) gear curve
    # every loop stable, with the margin the design promises (radius <= BOX_RADIUS)
    assert worst[0] <= BOX_RADIUS, worst


def test_shipped_c1_holds_the_gain_and_delay_checks_at_every_slope(bench):
    """C1's blocks were shrunk by its weight search (``design.mu.weights``): the benchmark's
    gain x2.5 and 2 ms checks at every gear slope, by the hand-built loop."""
    path = SHIPPED.with_name("mu_C1.json")
    if not path.exists():
        pytest.skip("mu_C1.json is not shipped")
    c1 = load_controller(path)
    plant = Plant.from_factors(bench, "nom", dict.fromkeys(FACTORS, 1.0))
    lin = [plant.linear(k) for k in plant.gear.slopes]
    ours = [_radius(x, c1, bench.h, delay=4) for x in lin]
    theirs = [r for _, r in linearized_radii(plant, c1, bench.h, delay=4)]
    assert ours == pytest.approx(theirs, abs=1e-9)             # the reference agrees
    for gain, delay in ((1.0, 1), (2.5, 1), (1.0, 4)):
        assert max(_radius(x, c1, bench.h, gain, delay) for x in lin) < 1, (gain, delay)
    # and the check can fail: a larger gain destabilizes the stiff slope
    assert max(_radius(x, c1, bench.h, 4.0, 1) for x in lin) > 1


@pytest.mark.parametrize("set", ["M1", "M2"])
def test_shipped_c2_meets_the_requirements_at_unseen_box_points(set, bench, shipped):
    """Seeded uniform points of each box (seed 2027, which no search of the design used)
    through the nonlinear evaluator: every requirement of the set met, settling
    and TNOISE below their limits."""
    from robustdesign.analysis.uncertainty import UncertaintyBox
    from robustdesign.evaluation.worstcase import evaluate_model

    box = UncertaintyBox.from_benchmark(bench, set)
    for t in box.sample(3, seed=2027, method="uniform"):
        v = evaluate_model(shipped, box.factors(t), set=set, bench=bench)
        assert v.met, v.failures
        assert v.ratio(bench) < 1.0


def test_shipped_c2_keeps_its_margin_at_the_m1_box_extremes(bench, shipped):
    """The M1 box's extremes (as ``_points`` for M2), by the hand-built loop."""
    plants = [Plant.from_factors(bench, "point", f) for f in _points(bench, "M1")]
    worst = max(_radius(p.linear(k), shipped, bench.h) for p in plants for k in p.gear.slopes)
    assert worst <= BOX_RADIUS, worst
