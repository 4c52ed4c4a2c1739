"""Grid margins of stacked loops from their partial fractions (numba kernel).

For each loop ``L(z) = C(z) z^-d sum_k r_k / (z - p_k)`` on a frequency grid,
the response is formed point by point and reduced at once to the four
screen margins of :func:`robustdesign.analysis.robust.grid_margins`: the
disk margin ``1 / max |1/(1+L) - 1/2|`` (as ``2 |1+L| / |1-L|``, squared
until the end), the gain margins from the crossings
of the negative real axis (linear interpolation of ``Im L`` between grid
points) and the delay margin from the crossings of ``|L| = 1`` (``log |L|``
interpolated, the phase interpolated along the chord; the logarithms taken
only where ``|L|^2 - 1`` changes sign).  No ``(loops, F)`` array is formed.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._response_kernel import modulus2

__all__ = ["disk_at_points", "grid_margins_from_fractions", "warm_up"]


@njit(cache=True, inline="always")
def _plant(poles, residues, m, z):
    """``sum_k r_k / (z - p_k)`` of loop ``m``, each term as ``r conj(d) / |d|^2`` (one real
    division; NaN for ``z = p_k``)."""
    g = 0j
    for k in range(poles.shape[1]):
        d = z - poles[m, k]
        g += residues[m, k] * d.conjugate() / modulus2(d)
    return g


@njit(cache=True, inline="always")
def _disk2(L):
    """``|1/(1+L) - 1/2|^2 = |1-L|^2 / |2(1+L)|^2`` (``inf`` at ``L = -1``)."""
    return modulus2(1.0 - L) / (4.0 * modulus2(1.0 + L))


@njit(cache=True, nogil=True, fastmath=False, error_model="numpy")
def grid_margins_from_fractions(poles, residues, cz, zgrid, omega):
    """Disk, upper and lower gain, and delay margins of each loop.

    Parameters
    ----------
    poles, residues : complex (M, n)
        The plant's partial fractions, one loop per row.
    cz : complex (F,)
        ``C(z) z^-d`` on the grid.
    zgrid : complex (F,)
        ``e^{j omega h}``.
    omega : float (F,)
        The grid (rad/s), increasing.

    Returns
    -------
    disk, gain_upper, gain_lower, delay : float (M,)
        ``inf``/``0``/``inf`` where the loop has no such crossing; a NaN in a
        loop's response makes its disk margin NaN.
    """
    M = poles.shape[0]
    F = zgrid.size
    disk = np.empty(M)
    up = np.empty(M)
    lo = np.empty(M)
    dm = np.empty(M)
    two_pi = 2.0 * math.pi
    for m in range(M):
        peak2 = 0.0                              # max |1/(1+L) - 1/2|^2 = |1-L|^2 / |2(1+L)|^2
        nan = False
        g_up, g_lo, tau_min = np.inf, 0.0, np.inf
        prev, prev2 = 0j, 0.0
        for f in range(F):
            L = cz[f] * _plant(poles, residues, m, zgrid[f])
            s2 = _disk2(L)
            if s2 != s2:
                nan = True
            elif s2 > peak2:
                peak2 = s2
            L2 = modulus2(L)
            if f > 0:
                a, b = prev, L
                if a.imag * b.imag < 0:
                    frac = a.imag / (a.imag - b.imag)
                    rex = a.real + frac * (b.real - a.real)
                    if rex < 0:
                        kk = -1.0 / rex
                        if kk > 1 and kk < g_up:
                            g_up = kk
                        elif kk < 1 and kk > g_lo:
                            g_lo = kk
                if (prev2 - 1.0) * (L2 - 1.0) < 0:   # |L| crosses 1 between the two points
                    la, lb = 0.5 * math.log(prev2), 0.5 * math.log(L2)
                    fx = la / (la - lb)
                    wx = omega[f - 1] * (omega[f] / omega[f - 1]) ** fx
                    q = b / a
                    ph = math.atan2(a.imag, a.real) + fx * math.atan2(q.imag, q.real)
                    tau = ((ph + math.pi) % two_pi) / wx
                    if tau < tau_min:
                        tau_min = tau
            prev, prev2 = L, L2
        if prev.real < 0:                        # z = -1: the last point, L real there
            kk = -1.0 / prev.real
            if kk > 1 and kk < g_up:
                g_up = kk
            elif kk < 1 and kk > g_lo:
                g_lo = kk
        disk[m] = np.nan if nan else 1.0 / math.sqrt(peak2)
        up[m], lo[m], dm[m] = g_up, g_lo, tau_min
    return disk, up, lo, dm


@njit(cache=True, nogil=True, fastmath=False, error_model="numpy")
def disk_at_points(poles, residues, z, cz):
    """Disk margin ``1 / max_i |1/(1 + L(z_i)) - 1/2|`` of each loop over its own points.

    Parameters
    ----------
    poles, residues : complex (M, n)
        The plant's partial fractions, one loop per row.
    z : complex (M, k)
        The points of each loop (on the unit circle).
    cz : complex (M, k)
        ``C(z) z^-d`` at those points.

    Returns
    -------
    float (M,)
        NaN where a response is NaN; 0 where ``L = -1`` at a point.
    """
    M = poles.shape[0]
    out = np.empty(M)
    for m in range(M):
        peak2 = 0.0
        nan = False
        for i in range(z.shape[1]):
            s2 = _disk2(cz[m, i] * _plant(poles, residues, m, z[m, i]))
            if s2 != s2:
                nan = True
            elif s2 > peak2:
                peak2 = s2
        out[m] = np.nan if nan else 1.0 / math.sqrt(peak2)
    return out


def warm_up() -> None:
    """Compile (or load from numba's cache) the kernels on two one-pole loops."""
    z = np.exp(1j * np.linspace(0.1, 3.0, 4))
    grid_margins_from_fractions(np.full((2, 1), 0.5 + 0j), np.ones((2, 1), dtype=complex),
                                np.ones(4, dtype=complex), z, np.linspace(1.0, 4.0, 4))
    disk_at_points(np.full((2, 1), 0.5 + 0j), np.ones((2, 1), dtype=complex),
                   np.tile(z, (2, 1)), np.ones((2, 4), dtype=complex))
