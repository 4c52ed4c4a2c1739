"""The four-mass plant as an LFT in the box's factors, against the plant model itself."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from robustdesign.design.mu import StructureError
from robustdesign.design.mu.four_mass import (FACTORS, FourMassLFT, UncertainFactor, box_factors,
                                              robust_stability_loop, sampling_error)
from robustdesign.plant import Plant


@pytest.mark.parametrize("segment", [0, 4])
def test_closing_the_lft_gives_the_perturbed_linear_model(bench, segment):
    """Every factor of M2 at seeded random points and corners: A, B exact."""
    k1 = bench.gear.slopes[segment]
    lft = FourMassLFT.build(bench, box_factors(bench, "M2"), k1)
    rng = np.random.default_rng(segment)
    points = [rng.uniform(-1, 1, 12) for _ in range(5)] + [np.ones(12), -np.ones(12)]
    for d in points:
        A, B = lft.close(d)
        f = lft.point_factors(d)
        ref = Plant.from_factors(bench, "p", f).linear(k1 * f["k1"])
        assert np.allclose(A, ref.A, rtol=1e-12, atol=1e-9 * np.abs(ref.A).max())
        assert np.allclose(B, ref.B, rtol=1e-12, atol=1e-12)
    assert lft.structure.m_shape == (14, 14)


def test_sampled_lft_is_the_nominal_sampled_loop_at_the_centre(bench):
    from robustdesign import reference_pid

    pid = reference_pid(bench)
    for k1 in bench.gear.slopes[::2]:
        lft = FourMassLFT.build(bench, box_factors(bench, "M1"), k1)
        a, e = sampling_error(lft, pid, bench, np.zeros(12))
        assert a == pytest.approx(e, abs=1e-10)
        N = robust_stability_loop(lft, pid, bench.h)
        assert N.dt == bench.h and N.ninputs == 14


def test_bad_boxes(bench):
    with pytest.raises(StructureError, match="no uncertain parameter"):
        FourMassLFT.build(bench, [], 16.7)
    with pytest.raises(StructureError, match="unknown factor 'k4'"):
        UncertainFactor("k4", 0.9, 1.1)
    with pytest.raises(StructureError, match="0 < lower < upper"):
        UncertainFactor("k1", 1.1, 0.9)
    with pytest.raises(StructureError, match="appears twice"):
        FourMassLFT.build(bench, [("k1", 0.9, 1.1), ("k1", 0.8, 1.2)], 16.7)
    with pytest.raises(StructureError, match="no uncertainty box 'M7'"):
        box_factors(bench, "M7")
    assert [f.name for f in box_factors(bench, "M1")] == list(FACTORS)


def test_sampled_lft_closes_to_the_exact_sampled_loop_at_corners(bench):
    """The ZOH of the uncertainty channels is an approximation: on the shipped
    tuned C2's loops its closed-loop spectral radius stays within 1e-3 of the
    exact ZOH of the perturbed plant at seeded corners of M2."""
    from robustdesign.controller import load_controller

    root = Path(__file__).resolve().parents[1]
    c = load_controller(root / "tests" / "data" / "overfit_tuned_C2.json")
    rng = np.random.default_rng(11)
    for k1 in (bench.gear.slopes[0], bench.gear.slopes[-1]):
        lft = FourMassLFT.build(bench, box_factors(bench, "M2"), k1)
        for _ in range(4):
            a, e = sampling_error(lft, c, bench, rng.choice([-1.0, 1.0], 12))
            assert abs(a - e) < 1e-3


def test_mixed_bound_of_a_benchmark_loop_two_solvers(bench):
    """One frequency of the tuned C2's loop over M2 at k1 = 100: AB13MD's mixed
    bound and the LMI agree; both far below the complex bound (real parameters)."""
    from robustdesign.controller import load_controller
    from robustdesign.design.mu import mu_upper, mu_upper_lmi
    from robustdesign.design.mu.analysis import frequency_response

    root = Path(__file__).resolve().parents[1]
    c = load_controller(root / "tests" / "data" / "overfit_tuned_C2.json")
    lft = FourMassLFT.build(bench, box_factors(bench, "M2"), bench.gear.slopes[-1])
    G = frequency_response(robust_stability_loop(lft, c, bench.h), [95.2])[0]
    s = lft.structure
    mixed, cplx = mu_upper(G, s), mu_upper(G, s.as_complex())
    lmi = mu_upper_lmi(G, s, rtol=1e-3)
    assert lmi == pytest.approx(mixed.beta, rel=5e-3)
    assert mixed.beta < 0.3 * cplx.beta


def test_box_factors_are_those_of_the_definition_given(definition_copy):
    """A definition of one's own (M2's k1 half-range 0.3 -> 0.2): the LFT's box follows
    that file, not the shipped one."""
    from robustdesign import load_benchmark

    text = definition_copy.read_text()
    old = "M2 = { Jm = 0.10, Ja1 = 0.30, Ja2 = 0.30, Ja3 = 0.30, k1 = 0.30,"
    assert old in text
    definition_copy.write_text(text.replace(old, old.replace("k1 = 0.30", "k1 = 0.20")))
    own = {f.name: f for f in box_factors(load_benchmark(definition_copy), "M2")}
    assert (own["k1"].lower, own["k1"].upper) == pytest.approx((0.8, 1.2))
    assert (own["k2"].lower, own["k2"].upper) == pytest.approx((0.7, 1.3))
