"""Mu-synthesis on the benchmark plant: a quick D-K design checked by independent means."""
from __future__ import annotations

from dataclasses import replace

import control
import numpy as np
import pytest

from robustdesign.analysis.family import PlantFamily
from robustdesign.design.hinf import MixedSensitivitySpec
from robustdesign.design.mu import StructureError
from robustdesign.design.mu.analysis import mu_analysis
from robustdesign.design.mu.four_mass import robust_stability_loop
from robustdesign.design.mu.synthesis import MuSpec, mu_synthesis, uncertain_plant
from robustdesign.design.weights import WeightError, constant, high_pass


def _spec(**kw):
    w = MixedSensitivitySpec(constant(1.2), high_pass(0.13, 40.0, 7.8), integral=3.6,
                             shift=2.6, Wn=6.8e-4)
    return MuSpec(w, (("k1", 0.6, 1.4), ("Ja1", 0.9, 1.1)), 58.35, **kw)


@pytest.fixture(scope="module")
def quick(bench):
    return mu_synthesis(bench, _spec(iterations=2, order=0, n_grid=40))


def test_quick_design_stabilizes_the_box_it_was_designed_for(quick, bench):
    # a discrete controller at h
    assert quick.controller.dt == bench.h
    # the D-K record: one bound per iteration; the reported bound is the best one
    assert len(quick.dk.mu_per_iteration) == 2
    assert quick.dk.bound == min(quick.dk.mu_per_iteration)
    # the kept bound never rises; the K-steps beat their incumbents; the note names the
    # reasons the raw bound need not fall (here: the shifted K-step problem)
    kept = quick.dk.bound_per_iteration
    assert kept[-1] == quick.dk.bound and all(b <= a for a, b in zip(kept, kept[1:]))
    assert quick.dk.k_step_monotone
    assert "shifted by sigma = 2.6 rad/s" in quick.dk.monotone_note
    assert quick.info["mu of the kept controller per iteration"].endswith(f"{kept[-1]:.4g}")
    assert quick.verify()
    # independent: the robust-stability mu (mixed, discrete loop, refined grid) of the
    # shipped controller over its own box is at most the robust-performance bound
    rs = mu_analysis(robust_stability_loop(quick.lft, quick.controller, bench.h),
                     quick.lft.structure, np.logspace(-1, np.log10(0.99 * np.pi / bench.h), 80),
                     lower=False, refine=True)
    assert rs.peak <= quick.dk.bound * 1.01
    # ... and closed-loop poles of the exact sampled plant at the box's corners agree
    if rs.peak < 1:
        fam = PlantFamily.from_benchmark(bench, sets=("nom",))
        assert all(abs(m.closed_loop_poles(quick.controller)).max() < 1
                   for m in fam if 0.6 * 58.35 <= m.k1 <= 1.4 * 58.35)


def test_corrupted_design_fails_verify(quick):
    dk = quick.dk
    steps = list(dk.steps)
    steps[dk.best] = replace(steps[dk.best], K=steps[dk.best].K * 20.0)
    assert not replace(quick, dk=replace(dk, steps=steps)).verify()


def test_box_margin_is_the_certificate_not_the_grid(quick, bench):
    """``MuResult.box_margin``: the shipped certificate checked in full proves the shipped
    C2 stable over M2 up to its stored scale (and M1 by inclusion), and the same
    certificate is refused for another controller (the quick design): never a proof
    borrowed from a grid or from another loop."""
    from pathlib import Path

    from robustdesign.analysis.box_certificate import load_certificate
    from robustdesign.controller import load_controller

    root = Path(__file__).resolve().parents[1] / "designs"
    path = root / "certificates" / "mu_C2_M2.json.gz"
    shipped = replace(quick, controller=load_controller(root / "controllers" / "mu_C2.json"))
    scale, line = shipped.box_margin("M2", path)
    assert scale == load_certificate(path).scale and scale >= 1 and line.startswith("proven")
    m1, _ = shipped.box_margin("M1", path)
    assert m1 > 1.9 * scale                     # M1 lies inside M2 x0.5 (its ranges halved)
    none, why = quick.box_margin("M2", path)
    assert none is None and why.startswith("not proven") and "controller" in why


def test_bad_inputs(bench):
    with pytest.raises(StructureError, match="no uncertain parameter"):
        uncertain_plant(bench, replace(_spec(), factors=()))
    with pytest.raises(WeightError, match="Wn must be a non-zero constant"):
        uncertain_plant(bench, replace(_spec(), weights=replace(_spec().weights, Wn=0.0)))
    s = control.tf("s")
    with pytest.raises(WeightError, match="Wu must be biproper"):
        uncertain_plant(bench, replace(_spec(), weights=replace(
            _spec().weights, Wu=control.ss(1 / (s + 10)))))


# The shipped pair designed again from its registered specs (the D-K iterations of
# designs/mu.py): tests/test_reproduction.py, to mu's stated tolerance.


def test_searched_factors_keep_the_centres_and_scale_the_half_widths(bench):
    """Hand-derived: M2's Jm range 1 +- 0.1 at box_fraction 0.5 is 1 +- 0.05; k1's range
    (the gear curve's slopes 16.7 ... 100 Nm/rad times 0.7 ... 1.3, over the design slope)
    keeps its centre at fraction 0.5 and halves its half-width."""
    from robustdesign.design.mu.four_mass import box_factors
    from robustdesign.design.mu.synthesis import DESIGN_SLOPE
    from robustdesign.design.mu.weights import searched_factors

    box = {f.name: f for f in box_factors(bench, "M2")}
    full = dict((n, (lo, hi)) for n, lo, hi in searched_factors(
        bench, {"k1_fraction": 1.0, "box_fraction": 1.0}, "M2", DESIGN_SLOPE))
    half = dict((n, (lo, hi)) for n, lo, hi in searched_factors(
        bench, {"k1_fraction": 0.5, "box_fraction": 0.5}, "M2", DESIGN_SLOPE))
    lo, hi = min(bench.gear.slopes), max(bench.gear.slopes)
    assert full["k1"] == pytest.approx((lo * box["k1"].lower / DESIGN_SLOPE,
                                        hi * box["k1"].upper / DESIGN_SLOPE))
    c, r = sum(full["k1"]) / 2, (full["k1"][1] - full["k1"][0]) / 2
    assert half["k1"] == pytest.approx((c - r / 2, c + r / 2))
    for n, f in box.items():
        if n != "k1":
            assert full[n] == pytest.approx((f.lower, f.upper))
            assert half[n] == pytest.approx((1 - f.half_width / 2, 1 + f.half_width / 2))
