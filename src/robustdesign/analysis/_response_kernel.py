"""Hessenberg solve of ``(p I - H) x = b`` at many points (numba kernel of :class:`SisoResponse`).

For each point ``p`` the upper-Hessenberg system is reduced row by row:
the active row and the next one are compared, the one with the larger
leading entry (by its squared modulus) becomes the pivot (partial pivoting between the two rows a
Hessenberg step involves), the other is eliminated, and ``x`` follows by
back substitution; ``G(p) = c x + d`` (Laub, IEEE TAC 26(2), 1981, sec. III).
``O(n^2)`` operations a point, no allocation inside the point loop.
"""
from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["hessenberg_response", "modulus2", "warm_up"]


@njit(cache=True, inline="always")
def modulus2(v):
    """``|v|^2`` (the pivot test: the same order as ``|v|``, without a hypot call)."""
    return v.real * v.real + v.imag * v.imag


@njit(cache=True, inline="always")
def _div(a, b):
    """``a / b``, NaN for ``b = 0`` (a pole at the point) instead of an exception."""
    if b.real == 0.0 and b.imag == 0.0:
        return complex(np.nan, np.nan)
    return a / b


@njit(cache=True, nogil=True, fastmath=False, error_model="numpy")
def hessenberg_response(H, b, c, d, p):
    """``c (p_i I - H)^{-1} b + d`` for every ``p_i`` (``H`` upper Hessenberg, n >= 1).

    A point where ``p_i I - H`` is singular (a pole of the model) gives NaN.
    """
    n = H.shape[0]
    out = np.empty(p.size, dtype=np.complex128)
    U = np.empty((n, n), dtype=np.complex128)     # pivot rows: U[k, j] is column k + j
    y = np.empty(n, dtype=np.complex128)
    row = np.empty(n, dtype=np.complex128)
    nxt = np.empty(n, dtype=np.complex128)
    x = np.empty(n, dtype=np.complex128)
    for i in range(p.size):
        s = p[i]
        for j in range(n):
            row[j] = -H[0, j]
        row[0] += s
        rhs = complex(b[0])
        for k in range(n - 1):
            w = n - k                              # active columns k..n-1
            for j in range(w):
                nxt[j] = -H[k + 1, k + j]
            nxt[1] += s
            r_next = complex(b[k + 1])
            if modulus2(nxt[0]) > modulus2(row[0]):
                for j in range(w):
                    t = row[j]
                    row[j] = nxt[j]
                    nxt[j] = t
                rhs, r_next = r_next, rhs
            m = _div(nxt[0], row[0])
            for j in range(w):
                U[k, j] = row[j]
            y[k] = rhs
            for j in range(1, w):
                row[j - 1] = nxt[j] - m * row[j]
            rhs = r_next - m * rhs
        x[n - 1] = _div(rhs, row[0])
        for k in range(n - 2, -1, -1):
            acc = y[k]
            for j in range(1, n - k):
                acc -= U[k, j] * x[k + j]
            x[k] = _div(acc, U[k, 0])
        g = d
        for j in range(n):
            g += c[j] * x[j]
        out[i] = g
    return out


def warm_up() -> None:
    """Compile (or load from numba's cache) the kernel on a one-state model."""
    one = np.ones(1)
    hessenberg_response(np.zeros((1, 1)), one, one, 0j, np.ones(1, dtype=complex))
