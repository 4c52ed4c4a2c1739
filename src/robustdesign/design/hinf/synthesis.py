"""Discrete H-infinity synthesis on any generalized plant: the w-plane, SB10AD, the closed loop.

The textbook part of :mod:`robustdesign.design.hinf` (its docstring: the bilinear map and
the two-Riccati solution); nothing here knows the benchmark.
"""
from __future__ import annotations

import numpy as np

from ...analysis.convert import tustin_inverse
from ..generalized import GeneralizedPlant
from ..result import DesignError

__all__ = ["HinfError", "w_plane", "shift_poles", "hinfsyn", "closed_loop", "sigma_max"]


class HinfError(DesignError):
    """The H-infinity problem has no solution for the given spec (the message says why)."""


def w_plane(A, B, C, D, h: float):
    """Exact bilinear image ``w = (2/h)(z-1)/(z+1)`` of a discrete (MIMO) system.

    :func:`robustdesign.analysis.convert.tustin_inverse` with ``alpha = 2/h``
    (the balanced scaling of ``convert.d2c``, here for the MIMO plant).

    Examples
    --------
    >>> import control
    >>> g = control.tf([0.1], [1.0, -0.9], 0.5)
    >>> s = control.ss(g)
    >>> gw = control.ss(*w_plane(s.A, s.B, s.C, s.D, 0.5))
    >>> z = np.exp(0.3j * 0.5); w = 2 / 0.5 * (z - 1) / (z + 1)
    >>> bool(np.isclose(control.evalfr(gw, w), control.evalfr(g, z)))
    True
    """
    try:
        return tustin_inverse(A, B, C, D, 2.0 / h)
    except ValueError:
        raise HinfError("a pole at z = -1 has no image in the w-plane") from None


def shift_poles(A, sigma):
    """``A + sigma I``: the state matrix of ``P(s - sigma)`` (poles moved right by sigma).

    Examples
    --------
    >>> shift_poles(np.array([[-1.0]]), 0.5)
    array([[-0.5]])
    """
    return A + sigma * np.eye(A.shape[0]) if A.size else A


def hinfsyn(P: GeneralizedPlant, factor: float = 1.02, gtol: float = 1e-4):
    """Central H-infinity controller ``u = K y`` of a generalized plant.

    Bisection on gamma by SLICOT SB10AD (``job=1``) from a feasible start (1,
    4, 16, ... until SB10AD finds a controller), then the central controller for ``factor * gamma_opt``
    (``job=4``); a non-zero ``D22`` is removed before and put back after
    (``K = K0 (I + D22 K0)^-1``, the loop shift of S&P 2005, section 9.3.3).

    Parameters
    ----------
    P : GeneralizedPlant
        Continuous; its ``u`` and ``y`` name the controls and measurements.
    factor, gtol : float

    Returns
    -------
    (K, gamma_opt, gamma) : control.StateSpace, float, float

    Notes
    -----
    ``gamma_opt`` is SB10AD's figure.  On a generalized plant with poles on
    the imaginary axis (the arm's rigid-body mode at s = 0, unshifted) SB10AD
    can report a gamma far below the norm its controller reaches (13x on
    ``design.lmi.hinf_plant`` of the nominal model); :func:`hinf_mixsyn`
    avoids this by its shift and reports the achieved weighted closed loop on a
    grid (``HinfResult.weighted``).
    Check ``||F_l(P, K)||_inf`` (:func:`closed_loop`) on other plants.
    When SB10AD finds no controller at ``factor * gamma_opt`` (its optimum a
    little optimistic, seen on the ill-conditioned D-scaled plants of the mu
    design), gamma steps geometrically, in eight steps, up to the level
    where the first controller was found; the returned ``gamma`` is the one
    used.

    Examples
    --------
    A static problem: ``z = [w + u; u]``, ``y = w``; ``K = -1/2`` gives the
    optimum ``gamma = 1/sqrt(2)``:

    >>> import control
    >>> sys = control.ss([[-1.0]], [[0.0, 1.0]], [[0.0], [0.0], [0.0]],
    ...                  [[1.0, 1.0], [0.0, 1.0], [1.0, 0.0]],
    ...                  inputs=["w", "u"], outputs=["z1", "z2", "y"])
    >>> K, g_opt, g = hinfsyn(GeneralizedPlant(sys, ("u",), ("y",)), factor=1.0001)
    >>> bool(abs(g_opt - 2 ** -0.5) < 1e-3)
    True
    """
    import control
    from slycot import sb10ad

    if not isinstance(P, GeneralizedPlant):
        raise TypeError(f"hinfsyn needs a GeneralizedPlant (named w, u -> z, y), got "
                        f"{type(P).__name__}")
    A, B, C, D = P.ordered
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    ncon, nmeas = len(P.u), len(P.y)
    D22 = D[-nmeas:, -ncon:].copy()
    D[-nmeas:, -ncon:] = 0.0

    def solve(gamma, job):
        try:
            return sb10ad(n, m, p, ncon, nmeas, gamma, A, B, C, D, job=job, gtol=gtol)
        except Exception as exc:     # slycot raises its own error classes
            return exc

    g0 = 1.0
    for _ in range(60):
        out = solve(g0, 4)
        if not isinstance(out, Exception):
            break
        g0 *= 4.0
    else:
        raise HinfError(f"no stabilizing H-infinity controller for any gamma up to {g0:.3g} "
                        f"(SB10AD: {out}); check stabilizability/detectability and that "
                        f"D12, D21 have full rank")
    out = solve(g0, 1)
    gamma_opt = float(out[0]) if not isinstance(out, Exception) else g0
    gamma = factor * gamma_opt
    out = solve(gamma, 4)
    if isinstance(out, Exception) and gamma < g0:
        # SB10AD's optimum can be a little optimistic on ill-conditioned plants;
        # step geometrically towards g0, where a controller was found
        for g in [gamma * (g0 / gamma) ** (k / 8) for k in range(1, 9)]:
            out = solve(g, 4)
            if not isinstance(out, Exception):
                gamma = g
                break
    if isinstance(out, Exception):
        raise HinfError(f"SB10AD failed at gamma = {gamma:.6g}: {out}")
    K0 = control.ss(out[1], out[2], out[3], out[4])
    K = control.feedback(K0, control.ss([], [], [], D22), sign=-1) if np.any(D22) else K0
    return K, gamma_opt, float(gamma)


def closed_loop(P: GeneralizedPlant, K0):
    """The weighted closed loop ``F_l(P, K0)`` (positive feedback ``u0 = K0 y_m``).

    Examples
    --------
    >>> import control
    >>> sys = control.ss([[-1.0]], [[0.0, 1.0]], [[0.0], [0.0], [0.0]],
    ...                  [[1.0, 1.0], [0.0, 1.0], [1.0, 0.0]],
    ...                  inputs=["w", "u"], outputs=["z1", "z2", "y"])
    >>> P = GeneralizedPlant(sys, ("u",), ("y",))
    >>> float(closed_loop(P, control.ss([], [], [], [[-0.5]])).D[0, 0])
    0.5
    """
    return P.lft(K0)


def sigma_max(sys, points) -> np.ndarray:
    """Largest singular value of ``sys`` at each of ``points`` (complex ``s`` or ``z``).

    Examples
    --------
    >>> import control
    >>> float(sigma_max(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), [0j])[0])
    1.0
    """
    from ...analysis._response import ss_response

    G = ss_response(sys.A, sys.B, sys.C, sys.D, points)
    return np.linalg.svd(G, compute_uv=False)[:, 0]
