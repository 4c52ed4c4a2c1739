"""Maintained libraries where they do the job, checked against what they replace.

* transmission zeros: SLICOT AB08ND (through python-control) against the
  roots of a transfer function's numerator and against the generalized
  eigenvalues of the full Rosenbrock pencil (the code it replaced);
* balanced truncation of discrete controllers with an integrator: SLICOT
  AB09MD (``balanced_truncation``'s default, which reduced the shipped
  designs) against the numpy square-root method it replaced
  (``method="numpy"``): the same Hankel singular values, the same unstable
  part kept, both within the same error bound on a grid.
* null spaces: ``scipy.linalg.null_space`` in the LMI synthesis
  (``test_lmi.py`` checks its gamma against SB10AD).
"""
from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.linalg

from robustdesign.analysis.convert import balanced_truncation, transmission_zeros
from robustdesign.analysis.family import PlantFamily
from robustdesign.design.registry import get


def _pencil_zeros(A, B, C, D):
    n = A.shape[0]
    M = np.block([[A, B], [C, D]])
    N = np.zeros_like(M)
    N[:n, :n] = np.eye(n)
    z = scipy.linalg.eigvals(M, N)
    return z[np.isfinite(z) & (np.abs(z) < 1e12)]


def _assert_same_roots(a, b, rtol):
    """Each root of ``a`` has one of ``b`` within ``rtol`` (relative), and the counts agree."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.size == b.size
    for x in a:
        assert np.abs(b - x).min() <= rtol * max(1.0, abs(x)), x
    for x in b:
        assert np.abs(a - x).min() <= rtol * max(1.0, abs(x)), x


def test_transmission_zeros_are_the_numerator_roots():
    num = np.poly([-0.5, -3.0 + 4.0j, -3.0 - 4.0j, 2.0])          # a zero in the RHP too
    den = np.poly([-1.0, -2.0, -5.0, -7.0, -11.0])
    s = control.ss(control.tf(num, den))
    _assert_same_roots(transmission_zeros(s.A, s.B, s.C, s.D), np.roots(num), 1e-9)


def test_transmission_zeros_of_the_arm_match_the_full_pencil(bench):
    m = PlantFamily.from_benchmark(bench, sets=("nom",))[0]
    c = m.continuous
    A, B, C, D = (np.asarray(X) for X in (c.A, c.B[:, :1], c.C[:1], c.D[:1, :1]))
    _assert_same_roots(transmission_zeros(A, B, C, D), _pencil_zeros(A, B, C, D), 1e-6)


@pytest.fixture(scope="module")
def full_sliding(bench):
    fam = PlantFamily.from_benchmark(bench, sets=("nom",))
    return get("sliding").design(fam, get("sliding").quick(), bench=bench).controller


@pytest.mark.parametrize("order", [4, 5, 7])
def test_slicot_ab09md_agrees_with_the_square_root_method(full_sliding, order):
    ours = balanced_truncation(full_sliding, order, method="numpy")
    lib = balanced_truncation(full_sliding, order)                  # AB09MD, the default
    assert ours.n_unstable == lib.n_unstable >= 1                # the integrator is kept
    big = ours.hsv > 1e-6 * ours.hsv.max()
    np.testing.assert_allclose(lib.hsv[big], ours.hsv[big], rtol=1e-6)
    assert lib.bound == pytest.approx(ours.bound, rel=1e-6)
    w = np.logspace(-2, np.log10(np.pi / full_sliding.dt), 3000)
    ref = full_sliding.freqresp(w)
    for r in (ours, lib):
        assert r.controller.order == order
        err = np.abs(ref - r.controller.freqresp(w)).max()
        assert err <= r.bound * (1 + 1e-9)
    np.testing.assert_allclose(lib.controller.freqresp(w), ours.controller.freqresp(w),
                               rtol=1e-6, atol=1e-9 * np.abs(ref).max())


def test_unknown_reduction_method_is_named(full_sliding):
    with pytest.raises(ValueError, match="method must be 'numpy' or 'slicot'"):
        balanced_truncation(full_sliding, 5, method="matlab")


def test_the_blas_record_does_not_depend_on_the_loading_order(monkeypatch):
    """The environment's BLAS list is the same whichever library a run loaded first
    (threadpoolctl lists them in loading order): a report of the same inputs is the same."""
    import threadpoolctl

    from robustdesign.environment import _blas

    libs = [{"internal_api": "openblas", "version": "0.3.30", "num_threads": 1,
             "filepath": "/x/scipy.libs/libscipy_openblas.so"},
            {"internal_api": "openblas", "version": "0.3.31", "num_threads": 1,
             "filepath": "/x/numpy.libs/libscipy_openblas64_.so"},
            {"internal_api": "openmp", "version": None, "num_threads": 2,
             "filepath": "/x/libgomp.so"}]
    seen = []
    for order in (libs, libs[::-1], [libs[1], libs[2], libs[0]]):
        monkeypatch.setattr(threadpoolctl, "threadpool_info", lambda order=order: list(order))
        seen.append(_blas())
    assert seen[0] == seen[1] == seen[2]
    assert [d["filepath"] for d in seen[0]] == sorted(d["filepath"] for d in libs)
