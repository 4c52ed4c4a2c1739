"""D-step of the D-K iteration: fitting frequency-wise scales with rational functions.

The upper bound's scale ``d(omega) > 0`` of a block is only a magnitude; the
H-infinity step needs a stable, minimum-phase ``d(s)`` with ``|d(j omega)| ~
d(omega)``, so that ``d(s)`` and ``d(s)^-1`` are both stable and can be absorbed
into the generalized plant (Doyle 1985; S&P 2005, section 8.12.1, "fit the
magnitude of each element of D(j omega) to a stable and minimum phase
transfer function").  Here:

    d(s) = k prod_i (s^2 + 2 zeta_zi w_zi s + w_zi^2) / (s^2 + 2 zeta_pi w_pi s + w_pi^2)
             [ x (s + a) / (s + b) for an odd order ]

with every ``k, zeta, w, a, b > 0`` by an exponential parametrization, so the
fit is stable and minimum phase by construction (no spectral factorization is
needed); the weighted least-squares error of ``log |d(j omega)|`` is
minimized by ``scipy.optimize.least_squares`` (trust-region reflective) from
seeded starts.  The weights (default: the mu upper bound at each frequency,
as MATLAB's ``musyn`` emphasizes the peak) make the fit good where the bound
is large, since the iteration's bound is set there.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ScaleFitError", "ScaleFit", "fit_scale"]


class ScaleFitError(ValueError):
    """The scale data cannot be fitted at the requested order."""


@dataclass(frozen=True)
class ScaleFit:
    """A fitted scale ``d(s)``: its transfer function and the fit's figures.

    Attributes
    ----------
    order : int
    num, den : ndarray
        Descending-power coefficients of ``d(s)``.
    rms_log_error : float
        Weighted RMS of ``log(|d(j omega)|) - log(data)`` (natural log).
    """

    order: int
    num: np.ndarray
    den: np.ndarray
    rms_log_error: float

    def ss(self):
        """``d(s)`` as a python-control state space.

        Examples
        --------
        >>> f = fit_scale([0.1, 1.0, 10.0], [2.0, 2.0, 2.0], 0)
        >>> float(f.ss().D[0, 0])
        2.0
        """
        import control

        return control.ss(control.tf(self.num, self.den))

    def magnitude(self, omega) -> np.ndarray:
        """``|d(j omega)|``.

        Examples
        --------
        >>> f = fit_scale([0.1, 1.0, 10.0], [3.0, 3.0, 3.0], 0)
        >>> np.round(f.magnitude([5.0]), 6)
        array([3.])
        """
        jw = 1j * np.asarray(omega, dtype=float)
        return np.abs(np.polyval(self.num, jw) / np.polyval(self.den, jw))


def _factors(theta, order):
    """Gain and monic numerator / denominator polynomials of the stable, minimum-phase d~(s)."""
    num, den = [np.array([1.0])], [np.array([1.0])]
    i = 1
    for _ in range(order // 2):
        zz, wz, zp, wp = np.exp(theta[i:i + 4])
        num.append(np.array([1.0, 2 * zz * wz, wz ** 2]))
        den.append(np.array([1.0, 2 * zp * wp, wp ** 2]))
        i += 4
    if order % 2:
        a, b = np.exp(theta[i:i + 2])
        num.append(np.array([1.0, a]))
        den.append(np.array([1.0, b]))
    return np.exp(theta[0]), num, den


def log_magnitude(theta, omega, order, shift=0.0):
    k, num, den = _factors(theta, order)
    p = shift + 1j * omega                       # d(j w) = d~(j w + shift)
    out = np.full(omega.shape, np.log(k))
    for a in num:
        out += np.log(np.abs(np.polyval(a, p)))
    for b in den:
        out -= np.log(np.abs(np.polyval(b, p)))
    return out


def scale_polynomials(theta, order, shift=0.0):
    """``d(s) = d~(s + shift)``: the roots of d~ moved left by ``shift``."""
    k, num, den = _factors(theta, order)
    zeros = np.concatenate([np.roots(a) for a in num]) - shift if order else np.zeros(0)
    poles = np.concatenate([np.roots(b) for b in den]) - shift if order else np.zeros(0)
    return k * np.real(np.poly(zeros)), np.real(np.poly(poles))


def fit_scale(omega, d, order: int, weight=None, starts: int = 8, seed: int = 0,
              shift: float = 0.0) -> ScaleFit:
    """Stable minimum-phase ``d(s)`` of ``order`` fitting ``|d(j omega)| ~ d``.

    Parameters
    ----------
    omega : array_like
        Frequencies (rad/s), positive.
    d : array_like
        Scale magnitudes, positive and finite.
    order : int
        Number of poles (= zeros) of ``d(s)``; 0 is a constant.
    weight : array_like, optional
        Non-negative weights of the log-magnitude errors (default 1).
    starts : int
        Seeded starting points of the local fit (the best is kept).
    seed : int
    shift : float
        Every pole and zero of ``d(s)`` lies at or left of ``-shift``: the fit is
        ``d(s) = d~(s + shift)`` with ``d~`` stable and minimum phase (for a
        K-step solved with a prescribed degree of stability ``sigma``, the
        scales' states must stay stable after the shift: ``shift > sigma``).

    Returns
    -------
    ScaleFit

    Raises
    ------
    ScaleFitError
        A negative or non-integer order, more parameters (``2 order + 1``) than
        data points, non-positive or non-finite data.

    Examples
    --------
    A first-order scale is recovered from its own magnitude:

    >>> w = np.logspace(-2, 2, 40)
    >>> f = fit_scale(w, np.abs((1j * w + 0.5) / (1j * w + 5.0)), 1)
    >>> bool(f.rms_log_error < 1e-6), np.round(f.den, 4).tolist()
    (True, [1.0, 5.0])
    """
    from scipy.optimize import least_squares

    if not (isinstance(order, (int, np.integer)) and order >= 0):
        raise ScaleFitError(f"scale order must be a non-negative integer, got {order!r}")
    omega, d = np.asarray(omega, dtype=float), np.asarray(d, dtype=float)
    if omega.shape != d.shape or omega.ndim != 1:
        raise ScaleFitError("omega and d must be 1-D arrays of the same length")
    if not (np.all(np.isfinite(d)) and np.all(d > 0)):
        raise ScaleFitError("scale data must be positive and finite")
    if not (np.all(np.isfinite(omega)) and np.all(omega > 0)):
        raise ScaleFitError("fit frequencies must be positive and finite")
    if 2 * order + 1 > omega.size:
        raise ScaleFitError(f"a scale of order {order} has {2 * order + 1} parameters, more "
                            f"than the {omega.size} frequency points to fit")
    wt = np.ones_like(d) if weight is None else np.sqrt(np.asarray(weight, dtype=float))
    target = np.log(d)
    if order == 0:
        k = float(np.sum(wt ** 2 * target) / np.sum(wt ** 2))
        err = float(np.sqrt(np.mean((wt * (target - k)) ** 2)))
        return ScaleFit(0, np.array([np.exp(k)]), np.array([1.0]), err)
    rng = np.random.default_rng(seed)
    lw = np.log(omega)
    best = None
    for j in range(starts):
        theta = [float(np.mean(target))]
        centres = np.linspace(lw.min(), lw.max(), order + 2)[1:-1]
        for c in range(order // 2):
            wc = centres[2 * c] + (rng.normal(0, 0.5) if j else 0.0)
            theta += [np.log(0.7), wc + 0.2, np.log(0.7), wc - 0.2]
        if order % 2:
            wc = centres[-1] + (rng.normal(0, 0.5) if j else 0.0)
            theta += [wc + 0.2, wc - 0.2]
        res = least_squares(lambda t: wt * (log_magnitude(t, omega, order, shift) - target),
                            np.array(theta), method="trf", x_scale=1.0, max_nfev=2000)
        if best is None or res.cost < best.cost:
            best = res
    num, den = scale_polynomials(best.x, order, shift)
    err = float(np.sqrt(np.mean(best.fun ** 2)))
    return ScaleFit(order, num, den, err)
