"""Grid margins of stacked loops from their partial fractions (numba kernel).

For each loop ``L(z) = C(z) z^-d sum_k r_k / (z - p_k)`` on a frequency grid,
the response is formed point by point and reduced at once to the four
screen margins of :func:`robustdesign.analysis.robust.grid_margins`: the
disk margin ``1 / max |1/(1+L) - 1/2|``, the gain margins from the crossings
of the negative real axis (linear interpolation of ``Im L`` between grid
points) and the delay margin from the crossings of ``|L| = 1`` (``log |L|``
interpolated, the phase interpolated along the chord).  No ``(loops, F)``
array is formed.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["grid_margins_from_fractions", "warm_up"]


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
    M, n = poles.shape
    F = zgrid.size
    disk = np.empty(M)
    up = np.empty(M)
    lo = np.empty(M)
    dm = np.empty(M)
    two_pi = 2.0 * math.pi
    for m in range(M):
        peak = 0.0
        nan = False
        g_up, g_lo, tau_min = np.inf, 0.0, np.inf
        prev = 0j
        for f in range(F):
            z = zgrid[f]
            g = 0j
            for k in range(n):
                g += residues[m, k] / (z - poles[m, k])
            L = cz[f] * g
            s = abs(1.0 / (1.0 + L) - 0.5)
            if s != s:
                nan = True
            elif s > peak:
                peak = s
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
                la, lb = math.log(abs(a)), math.log(abs(b))
                if la * lb < 0:
                    fx = la / (la - lb)
                    wx = omega[f - 1] * (omega[f] / omega[f - 1]) ** fx
                    q = b / a
                    ph = math.atan2(a.imag, a.real) + fx * math.atan2(q.imag, q.real)
                    tau = ((ph + math.pi) % two_pi) / wx
                    if tau < tau_min:
                        tau_min = tau
            prev = L
        if prev.real < 0:                        # z = -1: the last point, L real there
            kk = -1.0 / prev.real
            if kk > 1 and kk < g_up:
                g_up = kk
            elif kk < 1 and kk > g_lo:
                g_lo = kk
        disk[m] = np.nan if nan else 1.0 / peak
        up[m], lo[m], dm[m] = g_up, g_lo, tau_min
    return disk, up, lo, dm


def warm_up() -> None:
    """Compile (or load from numba's cache) the kernel on two one-pole loops."""
    z = np.exp(1j * np.linspace(0.1, 3.0, 4))
    grid_margins_from_fractions(np.full((2, 1), 0.5 + 0j), np.ones((2, 1), dtype=complex),
                                np.ones(4, dtype=complex), z, np.linspace(1.0, 4.0, 4))
