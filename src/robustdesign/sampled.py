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

from .controller import DiscreteController

__all__ = ["zoh", "delay_line", "closed_loop_matrix", "closed_loop_matrices", "spectral_radius"]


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
    import scipy.linalg  # here: an evaluation imports this package, not scipy
    E = scipy.linalg.expm(M * h)
    return E[:n, :n], E[:n, n:]


def delay_line(Ad: np.ndarray, Cy: np.ndarray, delay: int) -> tuple[np.ndarray, np.ndarray]:
    """The plant with its measurement delay line: ``(A, c)`` of ``[x; s]`` (module docstring).

    ``x+ = Ad x``, ``s_1+ = Cy x``, ``s_i+ = s_{i-1}``; the delayed measurement
    is ``c [x; s] = s_d`` (``Cy x`` when ``delay = 0``).  ``Ad`` and ``Cy`` may
    be stacks (leading axis: one plant each).

    Examples
    --------
    >>> A, c = delay_line(np.array([[0.5]]), np.array([[2.0]]), 2)
    >>> A.tolist(), c.tolist()
    ([[0.5, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 1.0, 0.0]], [[0.0, 0.0, 1.0]])
    """
    *k, n, _ = Ad.shape
    d = int(delay)
    A = np.zeros((*k, n + d, n + d))
    A[..., :n, :n] = Ad
    c = np.zeros((*k, 1, n + d))
    if d == 0:
        c[..., 0, :n] = Cy[..., 0, :]
    else:
        A[..., n, :n] = Cy[..., 0, :]
        for i in range(1, d):
            A[..., n + i, n + i - 1] = 1.0
        c[..., 0, n + d - 1] = 1.0
    return A, c


def closed_loop_matrices(Ad: np.ndarray, Bd: np.ndarray, Cy: np.ndarray,
                         ctrl: DiscreteController, gain=1.0, delay: int = 1) -> np.ndarray:
    """State matrices of the sampled loops ``[x; s; xc]``, one per stacked plant.

    The one closed loop of the package (module docstring): the plant with its
    :func:`delay_line`, ``e = -s_d``, the controller in series, ``u = g (Cc xc
    + Dc e)``.

    Parameters
    ----------
    Ad, Bd, Cy : ndarray
        Stacks of discrete plants from torque u to measured angle y, shapes
        (k, n, n), (k, n, 1), (k, 1, n).
    ctrl : DiscreteController
    gain : float or ndarray of shape (k,)
        Loop-gain factor on the controller output.
    delay : int
        Measurement delay in samples.

    Examples
    --------
    >>> P = DiscreteController.from_tf([0.5], [1.0], dt=1.0)
    >>> M = closed_loop_matrices(np.ones((2, 1, 1)), np.ones((2, 1, 1)), np.ones((2, 1, 1)),
    ...                          P, gain=np.array([1.0, 2.0]))
    >>> np.round(np.sort_complex(np.linalg.eigvals(M[1])), 6)
    array([0.5-0.866025j, 0.5+0.866025j])
    """
    k, n = Ad.shape[:2]
    A, c = delay_line(Ad, Cy, delay)
    nd, nc = A.shape[-1], ctrl.order
    N = nd + nc
    sel = np.zeros((k, 1, N))
    sel[:, :, :nd] = -c
    u_row = ctrl.D[0, 0] * sel
    u_row[:, :, nd:] += ctrl.C
    u_row = np.broadcast_to(np.asarray(gain, dtype=float), (k,))[:, None, None] * u_row
    M = np.zeros((k, N, N))
    M[:, :nd, :nd] = A
    M[:, :n, :] += Bd @ u_row
    M[:, nd:, :] = ctrl.B[None] @ sel
    M[:, nd:, nd:] += ctrl.A
    return M


def closed_loop_matrix(Ad: np.ndarray, Bd: np.ndarray, Cy: np.ndarray,
                       ctrl: DiscreteController, gain: float = 1.0,
                       delay: int = 1) -> np.ndarray:
    """State matrix of the sampled loop ``[x; s; xc]`` of one plant (:func:`closed_loop_matrices`).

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
    return closed_loop_matrices(Ad[None], Bd[None], Cy[None], ctrl, gain, delay)[0]


def spectral_radius(M: np.ndarray) -> float:
    """Largest eigenvalue modulus of ``M`` (0 for an empty matrix)."""
    return float(np.abs(np.linalg.eigvals(M)).max()) if M.size else 0.0
