"""Vertex values of the four-mass chain's characteristic function (numba kernels).

At one frequency the chain's mass impedances ``c_i = J_i s^2 + f_i s`` and
spring impedances ``z_i = k_i + d_i s`` each take four values at the corners
of a parameter box (two physical parameters each).  The kernels enumerate
the ``4^7 = 16384`` corners in the order::

    v = ((((((i_z3 * 4 + i_c4) * 4 + i_z2) * 4 + i_c3) * 4 + i_z1) * 4 + i_c2) * 4 + i_c1

(``i = 2 * bit(first parameter) + bit(second)``, ``(J, f)`` and ``(k, d)``)
and evaluate the continuant of the tridiagonal ``Z(s) = M s^2 + C s + K``
from its last row, hoisting every partial product out of the inner loops:
``e4 = c4 + z3``, ``e3 = (c3 + z2 + z3) e4 - z3^2``,
``e2 = (c2 + z1 + z2) e3 - z2^2 e4`` (the motor-angle numerator ``N``),
``D = (c1 + z1) e2 - z1^2 e3`` (the determinant), with their ``s``-derivatives.
"""
from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["corner_stats", "corner_values", "VERTICES"]

VERTICES = 4 ** 7

#: Rounding allowance of a proven bound: the square roots of the squared moduli are
#: rounded up by this factor (a few ulps).  A plain float: numba freezes it.
SQRT_ROUND_UP = 1.0 + 1e-15

_OPTS = dict(cache=True, nogil=True, fastmath=False, error_model="numpy")


@njit(**_OPTS)
def _item(cv, cd, zv, zd, a0, a1, qc, qd, lam, u, delta, n, out_g, out_dg, store):
    """One box at one frequency; statistics, and the values when ``store``.

    ``G = a1 D + qc N`` and ``dG/dw = j (a0 D + a1 D' + qc N') + qd N`` (``a0,
    a1`` the normalization's factors, ``qd = dQ/dw``); returns ``(min Re(u G) -
    delta |Re(u (G' - lam G))|, min Re(u G), max |N|, max |D|, max |G|, max |G'|)``;
    ``n[i]`` of the four values of impedance ``i`` (order ``c1..c4, z1..z3``)
    are visited (the distinct ones come first).
    """
    best = np.inf
    best0 = np.inf
    nmax = 0.0
    dmax = 0.0
    gmax = 0.0
    dgmax = 0.0
    v = 0
    for i_z3 in range(n[6]):
        z3, z3d = zv[2, i_z3], zd[2, i_z3]
        for i_c4 in range(n[3]):
            e4 = cv[3, i_c4] + z3
            e4d = cd[3, i_c4] + z3d
            for i_z2 in range(n[5]):
                z2, z2d = zv[1, i_z2], zd[1, i_z2]
                for i_c3 in range(n[2]):
                    a3 = cv[2, i_c3] + z2 + z3
                    a3d = cd[2, i_c3] + z2d + z3d
                    e3 = a3 * e4 - z3 * z3
                    e3d = a3d * e4 + a3 * e4d - 2.0 * z3 * z3d
                    for i_z1 in range(n[4]):
                        z1, z1d = zv[0, i_z1], zd[0, i_z1]
                        for i_c2 in range(n[1]):
                            a2 = cv[1, i_c2] + z1 + z2
                            a2d = cd[1, i_c2] + z1d + z2d
                            e2 = a2 * e3 - z2 * z2 * e4
                            e2d = a2d * e3 + a2 * e3d - 2.0 * z2 * z2d * e4 - z2 * z2 * e4d
                            n_abs = e2.real * e2.real + e2.imag * e2.imag
                            if n_abs > nmax:
                                nmax = n_abs
                            for i_c1 in range(n[0]):
                                a1c = cv[0, i_c1] + z1
                                d = a1c * e2 - z1 * z1 * e3
                                dd = ((cd[0, i_c1] + z1d) * e2 + a1c * e2d
                                      - 2.0 * z1 * z1d * e3 - z1 * z1 * e3d)
                                g = a1 * d + qc * e2
                                dg = 1j * (a0 * d + a1 * dd + qc * e2d) + qd * e2
                                if store:
                                    out_g[v] = g
                                    out_dg[v] = dg
                                r0 = (u * g).real
                                r = r0 - delta * abs((u * (dg - lam * g)).real)
                                if r < best:
                                    best = r
                                if r0 < best0:
                                    best0 = r0
                                d_abs = d.real * d.real + d.imag * d.imag
                                if d_abs > dmax:
                                    dmax = d_abs
                                g_abs = g.real * g.real + g.imag * g.imag
                                if g_abs > gmax:
                                    gmax = g_abs
                                dg_abs = dg.real * dg.real + dg.imag * dg.imag
                                if dg_abs > dgmax:
                                    dgmax = dg_abs
                                v += 1
    # squared moduli compared above; rounded up by a few ulps for the square roots
    up = SQRT_ROUND_UP
    return (best, best0, np.sqrt(nmax) * up, np.sqrt(dmax) * up, np.sqrt(gmax) * up,
            np.sqrt(dgmax) * up)


@njit(**_OPTS)
def corner_stats(cv, cd, zv, zd, a0, a1, qc, qd, lam, u, delta, n):
    """:func:`_item` statistics of ``K`` boxes; arrays ``(K, 4, 4)``, ``(K, 3, 4)``, ``(K,)``."""
    K = cv.shape[0]
    out = np.empty((K, 6))
    dummy = np.empty(1, dtype=np.complex128)
    for k in range(K):
        s = _item(cv[k], cd[k], zv[k], zd[k], a0[k], a1[k], qc[k], qd[k], lam[k], u[k],
                  delta[k], n[k], dummy, dummy, False)
        for j in range(6):
            out[k, j] = s[j]
    return out


@njit(**_OPTS)
def corner_values(cv, cd, zv, zd, a0, a1, qc, qd):
    """``G`` and ``dG/domega`` at the 16384 corners of one box (order of the module doc)."""
    g = np.empty(VERTICES, dtype=np.complex128)
    dg = np.empty(VERTICES, dtype=np.complex128)
    _item(cv, cd, zv, zd, a0, a1, qc, qd, 0j, 1.0 + 0j, 0.0, np.full(7, 4, np.int64), g, dg,
          True)
    return g, dg
