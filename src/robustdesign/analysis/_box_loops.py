"""Batched linear models of a box: many points x every gear slope at once.

Array functions only (no result objects).  For points ``t`` of an
:class:`~robustdesign.analysis.uncertainty.UncertaintyBox` they build the
matrices of :meth:`robustdesign.plant.Plant.linear` (eq. 9-16 of the paper)
for every gear slope, their ZOH at ``h`` (``expm`` of the block matrix,
Franklin, Powell & Workman eq. 4.58, batched by :func:`scipy.linalg.expm`),
the sampled closed loop of :func:`robustdesign.sampled.closed_loop_matrix`
and the loop's frequency response.  Shapes: ``P`` points, ``S`` slopes,
``n = 8`` plant states.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from .._tolerances import TIE_BREAK
from ..benchmark import Benchmark
from ..benchmark.definition import FACTOR_FIELDS
from ..controller import DiscreteController
from ..sampled import closed_loop_matrix

__all__ = ["physical", "continuous_stack", "zoh_stack", "LoopStructure", "radii",
           "thread_map"]

#: ``(e^x - 1)/x`` is taken as its series ``1 + x/2`` for ``|x| <`` this (error about
#: ``x^2/6 < 2e-17``, below the rounding of 1).
PHI_SERIES = 1e-8
#: ``zoh_stack`` falls back to ``expm`` when the 1-norm condition number of the
#: eigenvector matrix exceeds this.
MODAL_COND_MAX = 1e6

_IDX = {f: i for i, f in enumerate(FACTOR_FIELDS)}


def physical(bench: Benchmark, factors: np.ndarray) -> dict[str, np.ndarray]:
    """Physical parameters of factor rows ``(P, 12)``: J (P, 4), k2, k3, d (P, 3), f (P, 4)."""
    p, F = bench.plant, np.atleast_2d(factors)
    J = np.stack([p.Jm * F[:, _IDX["Jm"]], p.Ja1 * F[:, _IDX["Ja1"]],
                  p.Ja2 * F[:, _IDX["Ja2"]], p.Ja3 * F[:, _IDX["Ja3"]]], axis=1)
    d = np.stack([p.d1 * F[:, _IDX["d1"]], p.d2 * F[:, _IDX["d2"]],
                  p.d3 * F[:, _IDX["d3"]]], axis=1)
    f = np.stack([p.fm * F[:, _IDX["fm"]], p.fa1 * F[:, _IDX["fa"]],
                  p.fa2 * F[:, _IDX["fa"]], p.fa3 * F[:, _IDX["fa"]]], axis=1)
    return {"J": J, "k1": F[:, _IDX["k1"]], "k2": p.k2 * F[:, _IDX["k2"]],
            "k3": p.k3 * F[:, _IDX["k3"]], "d": d, "f": f}


def _chain(a, b, c) -> np.ndarray:
    """Stacked tridiagonal chain matrices of springs a, b, c (each shape (...))."""
    z = np.zeros_like(a)
    rows = [[a, -a, z, z], [-a, a + b, -b, z], [z, -b, b + c, -c], [z, z, -c, c]]
    return np.moveaxis(np.array(rows), (0, 1), (-2, -1))


def continuous_stack(bench: Benchmark, factors: np.ndarray,
                     slopes: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``A (P, S, 8, 8)`` and the torque input ``B (P, 1, 8)`` of each point and slope.

    ``slopes`` are the unscaled segment slopes (default: the definition's);
    each point's ``k1`` factor scales them, as ``Plant.from_factors`` does.
    """
    ph = physical(bench, factors)
    slopes = np.asarray(bench.gear.slopes if slopes is None else slopes, dtype=float)
    P, S = ph["J"].shape[0], slopes.size
    k1 = ph["k1"][:, None] * slopes[None, :]                               # (P, S)
    K = _chain(k1, np.broadcast_to(ph["k2"][:, None], (P, S)),
               np.broadcast_to(ph["k3"][:, None], (P, S)))                  # (P, S, 4, 4)
    D = _chain(ph["d"][:, 0], ph["d"][:, 1], ph["d"][:, 2])
    D = D + ph["f"][:, :, None] * np.eye(4)                                # (P, 4, 4)
    Jinv = 1.0 / ph["J"]
    A = np.zeros((P, S, 8, 8))
    A[:, :, :4, 4:] = np.eye(4)
    A[:, :, 4:, :4] = -Jinv[:, None, :, None] * K
    A[:, :, 4:, 4:] = (-Jinv[:, :, None] * D)[:, None]
    B = np.zeros((P, 1, 8))
    B[:, 0, 4] = Jinv[:, 0]
    return A, B


def zoh_stack(A: np.ndarray, B: np.ndarray, h: float, modal: bool = False):
    """ZOH ``(Ad, Bd)`` of stacked ``A (..., n, n)`` and ``B`` broadcastable to ``(..., n)``.

    By the modal form (Franklin, Powell & Workman, sec. 4.3.3): with
    ``A = V diag(lam) V^-1``, ``Ad = V diag(e^{lam h}) V^-1`` and
    ``Bd = V diag(phi(lam)) V^-1 B``, ``phi(lam) = (e^{lam h} - 1) / lam``
    (``h`` at ``lam = 0``).  The chain's eight modes are distinct; a stack
    whose eigenvector matrix is ill-conditioned (1-norm condition number above
    1e6) falls back to ``scipy.linalg.expm`` of the block matrix (eq. 4.58).  With ``modal``
    also the discrete poles ``e^{lam h}`` and the residues of ``qm / u``
    (``(V)_{0k} (V^-1 Bd)_k``): ``qm / u = sum_k res_k / (z - p_k)``.
    """
    n = A.shape[-1]
    Bb = np.broadcast_to(B, A.shape[:-2] + (n,))
    lam, V = np.linalg.eig(A)
    x = lam * h
    small = np.abs(x) < PHI_SERIES
    phi = h * np.where(small, 1 + x / 2, np.expm1(x) / np.where(small, 1, x))
    Vinv = np.linalg.inv(V)
    Ad = np.einsum("...ik,...k,...kj->...ij", V, np.exp(x), Vinv).real
    Bd = np.einsum("...ik,...k,...kj,...j->...i", V, phi, Vinv, Bb).real
    # 1-norm condition number of V (exact, from V^-1 at hand; within a factor n of the 2-norm's)
    bad = np.abs(V).sum(axis=-2).max(axis=-1) * np.abs(Vinv).sum(axis=-2).max(axis=-1) > MODAL_COND_MAX
    if np.any(bad):
        M = np.zeros(A[bad].shape[:-2] + (n + 1, n + 1))
        M[..., :n, :n] = A[bad] * h
        M[..., :n, n] = Bb[bad] * h
        import scipy.linalg  # here: an evaluation imports this package, not scipy
        E = scipy.linalg.expm(M)
        Ad[bad], Bd[bad] = E[..., :n, :n], E[..., :n, n]
    if not modal:
        return Ad, Bd
    poles = np.exp(x)
    res = V[..., 0, :] * np.einsum("...kj,...j->...k", Vinv, Bd.astype(complex))
    if np.any(bad):
        poles[bad], res[bad] = _modal_residues(Ad[bad], Bd[bad])
    return Ad, Bd, poles, res


def _modal_residues(Ad, Bd):
    """Poles and residues of ``e1^T (zI - Ad)^-1 Bd`` from the eigenvectors of ``Ad``."""
    lam, V = np.linalg.eig(Ad)
    vb = np.linalg.solve(V, Bd[..., None].astype(complex))[..., 0]
    return lam, V[..., 0, :] * vb


class LoopStructure:
    """The affine dependence of the closed-loop matrix on the plant's ``(Ad, Bd)``.

    ``M(Ad, Bd) = M_const + P^T Ad P + P^T Bd u_row`` with ``P = [I_n 0]``:
    only the first ``n`` rows depend on the plant (module ``discrete``), so
    the loop of any point is one array expression.
    """

    def __init__(self, ctrl: DiscreteController, n: int = 8, gain: float = 1.0, delay: int = 1):
        Cy = np.zeros((1, n))
        Cy[0, 0] = 1.0
        self.n, self.ctrl, self.gain, self.delay = n, ctrl, gain, int(delay)
        self.const = closed_loop_matrix(np.zeros((n, n)), np.zeros((n, 1)), Cy, ctrl, gain, delay)
        e1 = np.zeros((n, 1))
        e1[0, 0] = 1.0
        self.u_row = closed_loop_matrix(np.zeros((n, n)), e1, Cy, ctrl, gain, delay)[0].copy()
        self.size = self.const.shape[0]

    def matrices(self, Ad: np.ndarray, Bd: np.ndarray) -> np.ndarray:
        """Closed-loop matrices ``(..., N, N)`` of stacked ``Ad (..., n, n)``, ``Bd (..., n)``."""
        n = self.n
        M = np.broadcast_to(self.const, Ad.shape[:-2] + self.const.shape).copy()
        M[..., :n, :n] += Ad
        M[..., :n, :] += Bd[..., :, None] * self.u_row
        return M


def radii(M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Spectral radius and the critical pole (largest modulus, upper half-plane) of each matrix."""
    ev = np.linalg.eigvals(M)
    mod = np.abs(ev)
    i = np.argmax(mod + TIE_BREAK * (ev.imag >= 0), axis=-1)
    crit = np.take_along_axis(ev, i[..., None], axis=-1)[..., 0]
    return mod.max(axis=-1), np.where(crit.imag < 0, crit.conj(), crit)


@lru_cache(maxsize=None)
def _executor(threads: int):
    from concurrent.futures import ThreadPoolExecutor

    return ThreadPoolExecutor(threads, thread_name_prefix="robustdesign-box")


def thread_map(fn, parts: list, threads: int = 1) -> list:
    """``[fn(p) for p in parts]``, on a shared pool of ``threads`` threads when there are several.

    For batches of numpy's linear algebra and array arithmetic, which run
    without the GIL; each part is computed alike wherever it runs.
    """
    if len(parts) > 1 and threads > 1:
        return list(_executor(threads).map(fn, parts))
    return [fn(p) for p in parts]
