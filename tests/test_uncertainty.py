"""Uncertainty boxes: the definition's [uncertainty], the normalized map, samples, models.

References: the raw ``benchmark.toml`` read with tomllib (not through the
loader), ``Plant.from_factors`` / ``bench.model`` for the models of a point,
and the evaluator's own ``linearized_radii`` (scipy ``expm`` per model) for
the batched closed loops.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import shipped_data_dir, tomllib
from robustdesign import DefinitionError, Plant, load_benchmark, load_controller
from robustdesign.analysis import _box_loops as bl
from robustdesign.analysis.robust import BoxLoop
from robustdesign.analysis.uncertainty import (FACTOR_FIELDS, UncertainParameter,
                                               UncertaintyBox, UncertaintyError)
from robustdesign.evaluation.checks import linearized_radii


@pytest.fixture(scope="module")
def raw():
    with open(shipped_data_dir() / "benchmark.toml", "rb") as fh:
        return tomllib.load(fh)


@pytest.mark.parametrize("set_name", ["M1", "M2"])
def test_boxes_are_the_file_values(bench, raw, set_name):
    box = UncertaintyBox.from_benchmark(bench, set_name)
    half = raw["uncertainty"][set_name]
    assert box.names == tuple(half)
    for p in box.parameters:
        assert (p.lower, p.nominal, p.upper) == (1 - half[p.name], 1.0, 1 + half[p.name])


def test_listed_models_lie_in_their_box(bench):
    # BENCHMARK.md: the ten listed models of a set are a sample of its box
    for s in ("M1", "M2"):
        box = UncertaintyBox.from_benchmark(bench, s)
        for name in bench.model_names(s):
            t = box.coordinates(bench.factors(name))
            assert box.contains(t, tol=1e-9), name


def test_point_gives_the_model_of_its_factors(bench):
    box = UncertaintyBox.from_benchmark(bench, "M2")
    t = box.coordinates(bench.factors("M2:5"))
    assert np.allclose(box.plant(t).kernel_parameters(),
                       Plant.from_benchmark(bench, "M2:5").kernel_parameters(), rtol=1e-12)
    members = box.members(t)
    assert [m.k1 for m in members] == pytest.approx(
        [s * bench.factors("M2:5")["k1"] for s in bench.gear.slopes])
    assert np.allclose(members[2].plant.A, Plant.from_benchmark(bench, "M2:5").linear(members[2].k1).A)


def test_normalized_map_is_piecewise_linear_about_the_nominal():
    p = UncertainParameter("d1", 0.8, 1.5)          # asymmetric: 0.2 below, 0.5 above
    t = np.array([-1.0, -0.5, 0.0, 0.5, 1.0, 2.0])
    assert np.allclose(p.value(t), [0.8, 0.9, 1.0, 1.25, 1.5, 2.0])
    assert np.allclose(p.coordinate(p.value(t)), t)
    assert not p.symmetric and (p.center, p.radius) == pytest.approx((1.15, 0.35))
    s = p.scaled(2.0)
    assert (s.lower, s.upper) == pytest.approx((0.6, 2.0))
    assert p.max_scale == pytest.approx(5.0)


def test_corners_and_samples(bench):
    box = UncertaintyBox.from_ranges({"k1": 0.3, "Jm": (0.9, 1.2), "fa": 0.5}, bench)
    c = box.corners()
    assert c.shape == (8, 3) and {tuple(r) for r in c} == {
        (a, b, d) for a in (-1, 1) for b in (-1, 1) for d in (-1, 1)}
    for method in ("uniform", "lhs", "sobol"):
        a = box.sample(64, seed=3, method=method)
        assert a.shape == (64, 3) and np.all(np.abs(a) <= 1)
        assert np.array_equal(a, box.sample(64, seed=3, method=method))     # bit for bit
        assert not np.array_equal(a, box.sample(64, seed=4, method=method))
    # Latin hypercube: each of the 64 strata of every coordinate holds exactly one point
    lhs = box.sample(64, seed=1, method="lhs")
    for j in range(3):
        assert sorted(np.floor((lhs[:, j] + 1) / 2 * 64).astype(int)) == list(range(64))
    f = box.factor_array(np.array([[1.0, 1.0, -1.0]]))[0]
    assert dict(zip(FACTOR_FIELDS, f))["Jm"] == pytest.approx(1.2)
    assert dict(zip(FACTOR_FIELDS, f))["fa"] == pytest.approx(0.5)
    assert dict(zip(FACTOR_FIELDS, f))["d1"] == 1.0


@pytest.mark.parametrize("dim", [1, 2, 5, 12, 31, 64, 65])
def test_sobol_points_are_scipys_bit_for_bit(dim):
    """The box samples' own Sobol' sequence against ``scipy.stats.qmc.Sobol`` (LMS +
    digital shift, the same seeds); beyond the shipped direction numbers, scipy itself."""
    import warnings

    from scipy.stats import qmc

    from robustdesign.analysis._sobol import MAX_DIM, sobol_points

    for n, seed in ((1, 0), (7, 1), (64, 3), (1024, 0), (1500, 123456789)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            ref = qmc.Sobol(d=dim, scramble=True, seed=seed).random(n)
        assert np.array_equal(sobol_points(dim, n, seed), ref), (dim, n, seed)
    assert MAX_DIM == 64
    # a balanced sequence: each half of every coordinate holds half of 2^m points
    u = sobol_points(dim, 256, 5)
    assert np.all((u < 0.5).sum(axis=0) == 128)


@pytest.mark.parametrize("dim", [1, 3, 12])
def test_latin_hypercube_points_are_scipys_bit_for_bit(dim):
    """The box samples' own Latin hypercube against ``scipy.stats.qmc.LatinHypercube``
    (the same seeds), and its defining property: one point in every stratum."""
    from scipy.stats import qmc

    from robustdesign.analysis._ranges import latin_hypercube

    for n, seed in ((1, 0), (7, 1), (256, 3), (1000, 123456789)):
        ref = qmc.LatinHypercube(d=dim, seed=seed).random(n)
        assert np.array_equal(latin_hypercube(dim, n, seed), ref), (dim, n, seed)
    u = latin_hypercube(dim, 50, 9)
    assert np.all(np.sort(np.floor(u * 50), axis=0) == np.arange(50)[:, None])
    generator = np.random.default_rng(4)           # not an integer seed: scipy's own
    assert latin_hypercube(dim, 5, generator).shape == (5, dim)


@pytest.mark.parametrize("make, words", [
    (lambda: UncertainParameter("Jx", 0.9, 1.1), "unknown uncertain parameter 'Jx'"),
    (lambda: UncertainParameter("k1", 1.1, 0.9), "empty or inverted"),
    (lambda: UncertainParameter("k1", 1.0, 1.0), "empty or inverted"),
    (lambda: UncertainParameter("k1", float("nan"), 1.1), "must be finite"),
    (lambda: UncertainParameter("d1", 0.0, 1.5), "non-positive"),
    (lambda: UncertainParameter("d1", -0.5, 1.5), "non-positive"),
    (lambda: UncertainParameter("d1", 1.1, 1.5), "outside its range"),
    (lambda: UncertainParameter.relative("d1", 1.2), "non-positive"),
    (lambda: UncertaintyBox.from_ranges({}), "at least one"),
    (lambda: UncertaintyBox([UncertainParameter.relative("k1", .1)] * 2), "more than once"),
    (lambda: UncertaintyBox.from_benchmark(set="M3"), "unknown uncertainty box 'M3'"),
    (lambda: UncertaintyBox.from_benchmark(set="M2").scaled(2.0), "non-positive"),
    (lambda: UncertaintyBox.from_ranges({"k1": 0.1}).sample(0), "positive integer"),
    (lambda: UncertaintyBox.from_ranges({"k1": 0.1}).sample(4, method="grid"), "unknown sampling"),
    (lambda: UncertaintyBox.from_ranges({"k1": 0.1}).plant([0.0, 1.0]), "1 normalized"),
    (lambda: UncertaintyBox.from_ranges({"k1": 0.1}).plant([float("nan")]), "NaN"),
])
def test_bad_boxes_are_one_clear_error(make, words):
    with pytest.raises(UncertaintyError, match=words) as info:
        make()
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("line, words", [
    ("M1 = { Jx = 0.1 }", "'uncertainty.M1.Jx' is not a factor"),
    ("M1 = { k1 = 1.0 }", "'uncertainty.M1.k1' must be a relative half-range"),
    ("M1 = { k1 = -0.1 }", "'uncertainty.M1.k1' must be a relative half-range"),
    ("M1 = { k1 = nan }", "'uncertainty.M1.k1' must be finite"),
    ('M1 = { k1 = "big" }', "'uncertainty.M1.k1' must be a number"),
    ("M1 = 0.1", "[uncertainty.M1] must be a table"),
])
def test_definition_uncertainty_is_validated(definition_copy, line, words):
    text = definition_copy.read_text()
    head, _, _ = text.partition("[uncertainty]")
    definition_copy.write_text(head + "[uncertainty]\n" + line + "\n")
    with pytest.raises(DefinitionError, match=words.replace("[", r"\[").replace("]", r"\]")):
        load_benchmark(definition_copy)


def test_definition_without_uncertainty_loads_with_no_boxes(definition_copy):
    text = definition_copy.read_text()
    definition_copy.write_text(text.partition("[uncertainty]")[0])
    b = load_benchmark(definition_copy)
    assert b.uncertainty == {}
    with pytest.raises(UncertaintyError, match="the definition has none"):
        UncertaintyBox.from_benchmark(b, "M2")


def test_batched_loops_equal_the_evaluator_radii(bench):
    """The batched ZOH (modal form) and closed loop against ``linearized_radii`` (expm)."""
    ctrl = load_controller("tests/data/overfit_tuned_C2.json")
    box = UncertaintyBox.from_benchmark(bench, "M2")
    pts = np.concatenate([box.corners()[::257], box.sample(16, seed=5)])
    r, crit = BoxLoop(ctrl, box).radii(pts)
    for t, row, c in zip(pts, r, crit):
        ref = [x for _, x in linearized_radii(box.plant(t), ctrl, bench.h)]
        assert np.allclose(row, ref, rtol=0, atol=1e-10)
        assert np.allclose(np.abs(c), row, atol=1e-12)
    A, B = bl.continuous_stack(bench, box.factor_array(pts[:3]))
    for i in range(3):
        for s, k1 in enumerate(box.plant(pts[i]).gear.slopes):
            assert np.allclose(A[i, s], box.plant(pts[i]).linear(k1).A, rtol=1e-13)
            assert np.allclose(B[i, 0], box.plant(pts[i]).linear(k1).B[:, 0], rtol=1e-13)
