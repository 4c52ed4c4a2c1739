"""Frequency response of state-space matrices on a grid (private helper).

``G(p) = C (p I - A)^{-1} B + D`` evaluated at many points ``p`` at once with
one batched linear solve, so it is exact to rounding at every point (no
eigen-decomposition whose conditioning could spoil the flexible modes).
"""
from __future__ import annotations

import numpy as np

__all__ = ["ss_response", "grid_points", "SisoResponse"]


def grid_points(omega, dt: float | None) -> np.ndarray:
    """``j omega`` (continuous, ``dt`` None or 0) or ``exp(j omega dt)`` (discrete).

    Examples
    --------
    >>> grid_points([0.0, 1.0], None)
    array([0.+0.j, 0.+1.j])
    >>> complex(grid_points([np.pi], 1.0)[0]).real
    -1.0
    """
    omega = np.asarray(omega, dtype=float)
    if omega.ndim != 1:
        raise ValueError(f"omega must be a 1-D array of frequencies, got shape {omega.shape}")
    if not np.all(np.isfinite(omega)):
        raise ValueError("omega has NaN or infinite entries")
    return 1j * omega if not dt else np.exp(1j * omega * dt)


def ss_response(A, B, C, D, points) -> np.ndarray:
    """``C (p I - A)^{-1} B + D`` for every ``p`` in ``points``.

    Parameters
    ----------
    A, B, C, D : array_like
        Shapes (n, n), (n, m), (q, n), (q, m).
    points : array_like of complex
        Shape (N,).

    Returns
    -------
    ndarray of complex, shape (N, q, m)

    Examples
    --------
    >>> g = ss_response([[-1.0]], [[1.0]], [[1.0]], [[0.0]], [0j, 1j])
    >>> np.round(g[:, 0, 0], 6)
    array([1. +0.j , 0.5-0.5j])
    """
    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, C, D))
    p = np.asarray(points, dtype=complex).ravel()
    n = A.shape[0]
    if n == 0 or A.size == 0:
        return np.broadcast_to(D.astype(complex), (p.size,) + D.shape).copy()
    M = p[:, None, None] * np.eye(n) - A
    X = np.linalg.solve(M, np.broadcast_to(B.astype(complex), (p.size,) + B.shape))
    return C @ X + D


class SisoResponse:
    """``c (p I - A)^{-1} b + d`` of a SISO model at many points, in ``O(n^2)`` each.

    ``A`` is balanced, ``A_b = S^-1 A S`` with ``S`` diagonal in powers of 2
    (LAPACK's ``gebal``), then reduced once to upper Hessenberg form
    ``H = Q^T A_b Q`` (orthogonal ``Q``); each ``(p I - H) x = Q^T S^-1 b`` is then solved by Gaussian
    elimination with partial pivoting between the two rows a Hessenberg step
    involves, vectorized over the points, and ``G(p) = (c S Q) x + d`` (Laub,
    "Efficient multivariable frequency response computations", IEEE TAC
    26(2), 1981, sec. III).  Both steps are backward stable, as is the
    batched LU solve of :func:`ss_response`, whose values it matches to
    rounding.  Fewer than :attr:`FEW` points go to that solve.

    Parameters
    ----------
    A, B, C, D : array_like
        Shapes (n, n), (n, 1), (1, n), (1, 1).

    Examples
    --------
    >>> g = SisoResponse([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    >>> np.round(g(np.array([0j, 1j])), 6)
    array([1. +0.j , 0.5-0.5j])
    """

    #: Below this many points the batched LU solve of :func:`ss_response` is faster
    #: (its cost is a call per point, the elimination's a numpy call per state).
    FEW = 160

    def __init__(self, A, B, C, D):
        import scipy.linalg  # deferred: the evaluator imports this package

        A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, C, D))
        self._abcd = (A, B, C, D)
        if B.shape[1] != 1 or C.shape[0] != 1:
            raise ValueError(f"SisoResponse needs one input and one output, got "
                             f"B {B.shape}, C {C.shape}")
        self.n = A.shape[0]
        self.d = complex(D[0, 0])
        if self.n:
            # balance first (a diagonal similarity by powers of 2, exact): the orthogonal
            # reduction then mixes entries of comparable size only
            Ab, (scale, perm) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
            H, Q = scipy.linalg.hessenberg(Ab, calc_q=True)
            self.H, self.b, self.c = H, Q.T @ (B[:, 0] / scale), (C[0] * scale) @ Q
        else:
            self.H, self.b, self.c = A, np.zeros(0), np.zeros(0)

    def __call__(self, points) -> np.ndarray:
        """``G(p)`` for every ``p`` in ``points`` (shape (N,)), complex (N,)."""
        p = np.asarray(points, dtype=complex).ravel()
        n, H = self.n, self.H
        if n == 0:
            return np.full(p.size, self.d)
        if p.size < self.FEW:
            return ss_response(*self._abcd, p)[:, 0, 0]
        # the active row (columns k..n-1) and its right-hand side, points along axis 1
        row = np.empty((n, p.size), dtype=complex)
        row[:] = -H[0, :, None]
        row[0] += p
        rhs = np.full(p.size, self.b[0], dtype=complex)
        upper, ys = [], []
        with np.errstate(divide="ignore", invalid="ignore"):
            for k in range(n - 1):
                nxt = np.empty((n - k, p.size), dtype=complex)
                nxt[:] = -H[k + 1, k:, None]
                nxt[1] += p
                swap = np.abs(nxt[0]) > np.abs(row[0])
                top = np.where(swap, nxt, row)
                low = np.where(swap, row, nxt)
                r_top = np.where(swap, self.b[k + 1], rhs)
                r_low = np.where(swap, rhs, self.b[k + 1])
                m = low[0] / top[0]
                upper.append(top)
                ys.append(r_top)
                row = low[1:] - m * top[1:]
                rhs = r_low - m * r_top
            x = [rhs / row[0]]
            for k in range(n - 2, -1, -1):
                U = upper[k]
                acc = ys[k] - np.einsum("jN,jN->N", U[1:], np.array(x[::-1]))
                x.append(acc / U[0])
        X = np.array(x[::-1])
        return self.c @ X + self.d
