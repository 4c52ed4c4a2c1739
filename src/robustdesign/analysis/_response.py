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
    involves, point by point, and ``G(p) = (c S Q) x + d`` (Laub,
    "Efficient multivariable frequency response computations", IEEE TAC
    26(2), 1981, sec. III).  Both steps are backward stable, as is the
    batched LU solve of :func:`ss_response`, whose values it matches to
    rounding.  The elimination runs in a compiled kernel
    (:mod:`._response_kernel`).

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

    def __init__(self, A, B, C, D):
        import scipy.linalg  # deferred: the evaluator imports this package

        A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, C, D))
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
            self.H = np.ascontiguousarray(H)
            self.b = np.ascontiguousarray(Q.T @ (B[:, 0] / scale))
            self.c = np.ascontiguousarray((C[0] * scale) @ Q)
        else:
            self.H, self.b, self.c = A, np.zeros(0), np.zeros(0)

    def __call__(self, points) -> np.ndarray:
        """``G(p)`` for every ``p`` in ``points`` (shape (N,)), complex (N,)."""
        p = np.asarray(points, dtype=complex).ravel()
        if self.n == 0:
            return np.full(p.size, self.d)
        from ._response_kernel import hessenberg_response  # numba, on first use

        return hessenberg_response(self.H, self.b, self.c, self.d, p)
