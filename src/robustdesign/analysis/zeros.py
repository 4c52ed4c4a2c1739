"""Transmission zeros of state-space systems (SLICOT AB08ND, through slycot)."""
from __future__ import annotations

import numpy as np

__all__ = ["transmission_zeros"]


def transmission_zeros(A, B, C, D) -> np.ndarray:
    """Finite transmission zeros of a state-space system.

    SLICOT AB08ND (slycot's ``ab08nd``, as python-control's
    ``StateSpace.zeros`` calls it) reduces the Rosenbrock pencil ``[[A - zI, B], [C, D]]`` to one of full rank
    before its generalized eigenvalues are taken (Emami-Naeini & Van Dooren
    1982), which is better conditioned than the eigenvalues of the full
    pencil.

    Examples
    --------
    >>> import control
    >>> s = control.ss(control.tf([1.0, 3.0, 2.0], [1.0, 12.0, 47.0, 60.0]))
    >>> np.round(np.sort(transmission_zeros(s.A, s.B, s.C, s.D).real), 9)
    array([-2., -1.])
    """
    import scipy.linalg
    from slycot import ab08nd

    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, C, D))
    if A.size == 0:
        return np.zeros(0, complex)
    out = ab08nd(A.shape[0], B.shape[1], C.shape[0], A, B, C, D)
    nu = out[0]             # the reduced pencil (Af, Bf) of order nu, its eigenvalues the zeros
    if nu == 0:
        return np.zeros(0, complex)
    z = scipy.linalg.eigvals(out[8][:nu, :nu], out[9][:nu, :nu]).astype(complex)
    return z[np.isfinite(z) & (np.abs(z) < 1e12)]
