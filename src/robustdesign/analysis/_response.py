"""Frequency response of state-space matrices on a grid (private helper).

``G(p) = C (p I - A)^{-1} B + D`` evaluated at many points ``p`` at once with
one batched linear solve, so it is exact to rounding at every point (no
eigen-decomposition whose conditioning could spoil the flexible modes).
"""
from __future__ import annotations

import numpy as np

__all__ = ["ss_response", "grid_points"]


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
