"""Sampled linear models of the loop: ZOH discretization, delay, closed loop.

The closed loop of the benchmark, linearized at one gear slope::

    x+   = Ad x + Bd u                  plant, ZOH at h (inputs held)
    s+   = [C x; s_1 .. s_{d-1}]        measurement delay line, d samples
    e    = -s_d     (e = -C x if d = 0)
    xc+  = Ac xc + Bc e,   u = g (Cc xc + Dc e)

Saturation and noise are left out: this is the small-signal loop whose poles
decide the benchmark's "linearized loop is stable" requirement.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg

from ..controller import DiscreteController

__all__ = ["zoh", "closed_loop_matrix", "spectral_radius"]


def zoh(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretization ``(Ad, Bd)`` of ``x' = A x + B u``.

    Uses the block exponential ``expm([[A, B], [0, 0]] h)`` (Franklin, Powell &
    Workman, *Digital Control of Dynamic Systems*, eq. 4.58).

    Examples
    --------
    >>> Ad, Bd = zoh(np.array([[0.0]]), np.array([[1.0]]), 0.5)
    >>> float(Ad[0, 0]), float(Bd[0, 0])
    (1.0, 0.5)
    """
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = scipy.linalg.expm(M * h)
    return E[:n, :n], E[:n, n:]


def closed_loop_matrix(Ad: np.ndarray, Bd: np.ndarray, Cy: np.ndarray,
                       ctrl: DiscreteController, gain: float = 1.0,
                       delay: int = 1) -> np.ndarray:
    """State matrix of the sampled loop ``[x; s; xc]`` (module docstring).

    Parameters
    ----------
    Ad, Bd, Cy : ndarray
        Discrete plant from torque u to measured angle y, shapes (n, n), (n, 1), (1, n).
    ctrl : DiscreteController
        ``u = C(z) e``, ``e = -y`` delayed.
    gain : float
        Loop-gain factor on the controller output.
    delay : int
        Measurement delay in samples.

    Examples
    --------
    Integrator plant, proportional controller ``u = 0.5 e``, one-sample delay:
    the loop ``x+ = x - 0.5 s``, ``s+ = x`` has poles ``0.5 +- 0.5j``.

    >>> P = DiscreteController.from_tf([0.5], [1.0], dt=1.0)
    >>> M = closed_loop_matrix(np.eye(1), np.eye(1), np.eye(1), P)
    >>> np.round(np.sort_complex(np.linalg.eigvals(M)), 6)
    array([0.5-0.5j, 0.5+0.5j])
    """
    n, nc, d = Ad.shape[0], ctrl.order, int(delay)
    Ac, Bc, Cc, Dc = ctrl.A, ctrl.B, ctrl.C, ctrl.D
    N = n + d + nc
    M = np.zeros((N, N))
    # e = -S y_delayed, with S selecting the last delay state (or C x when d = 0)
    sel = np.zeros((1, N))
    if d == 0:
        sel[0, :n] = -Cy[0]
    else:
        sel[0, n + d - 1] = -1.0
    ix, ic = slice(0, n), slice(n + d, N)
    u_row = gain * (Dc @ sel)
    u_row[:, ic] += gain * Cc
    M[ix, :] = Ad @ np.eye(n, N) + Bd @ u_row
    if d:
        M[n, ix] = Cy[0]
        for i in range(1, d):
            M[n + i, n + i - 1] = 1.0
    M[ic, :] = Bc @ sel
    M[ic, ic] += Ac
    return M


def spectral_radius(M: np.ndarray) -> float:
    """Largest eigenvalue modulus of ``M`` (0 for an empty matrix)."""
    return float(np.abs(np.linalg.eigvals(M)).max()) if M.size else 0.0
