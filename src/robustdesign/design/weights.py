"""Weight shapes for H-infinity designs, and the checks a weight must pass.

First- and second-order shapes from the three numbers a designer thinks in:
the low-frequency gain, the high-frequency gain and the crossover frequency
where the weight's magnitude passes 1 (Skogestad & Postlethwaite,
*Multivariable Feedback Control*, 2nd ed. 2005, eq. 2.105 (performance
weight) and eq. 2.106 (its steeper n-th order form)).  All weights are
python-control ``StateSpace`` objects (continuous time; in the w-plane of a
sampled design their frequencies are the warped ones, see
:mod:`robustdesign.design.hinf`).

``check_weight`` is what every design runs on its weights before synthesis:
a weight must be a finite, proper, stable SISO system; an improper or
unstable one gets an error that says so.
"""
from __future__ import annotations

import numpy as np

__all__ = ["WeightError", "low_pass", "high_pass", "second_order", "shaping",
           "constant", "check_weight", "INTEGRATOR_TOL", "HALF_PLANE_TOL"]

#: A weight's pole within this of s = 0 (relative to its largest pole, at least 1 rad/s)
#: is an integrator.
INTEGRATOR_TOL = 1e-9
#: A weight's pole with a real part above ``-HALF_PLANE_TOL`` (same scale) is not stable.
HALF_PLANE_TOL = 1e-12


class WeightError(ValueError):
    """A weight or shaping filter that a synthesis cannot use (the message says why)."""


def _positive(**values):
    for name, v in values.items():
        if not (np.isfinite(v) and v > 0):
            raise WeightError(f"{name} must be a positive finite number, got {v!r}")


def _ss(num, den, name):
    import control

    return control.ss(control.tf(num, den), name=name)


def constant(gain: float, name: str = "W"):
    """A static weight.

    Examples
    --------
    >>> float(constant(2.0).D[0, 0])
    2.0
    """
    import control

    if not np.isfinite(gain):
        raise WeightError(f"weight gain must be finite, got {gain!r}")
    return control.ss([], [], [], [[float(gain)]], name=name)


def _first_order(dc_gain, crossover, hf_gain, name):
    """``(hf s + dc c) / (s + c)`` with ``c`` such that ``|W(j crossover)| = 1``.

    ``|W(j wc)|^2 = (hf^2 wc^2 + dc^2 c^2) / (wc^2 + c^2) = 1`` gives
    ``c = wc sqrt((1 - hf^2) / (dc^2 - 1))``.
    """
    c = crossover * np.sqrt((1.0 - hf_gain**2) / (dc_gain**2 - 1.0))
    return _ss([hf_gain, dc_gain * c], [1.0, c], name)


def low_pass(dc_gain: float, crossover: float, hf_gain: float, name: str = "W_P"):
    """First-order weight: ``dc_gain`` at DC, ``hf_gain`` at high frequency.

    ``W(s) = (s / M + wb) / (s + wb A)`` with ``1 / M = hf_gain``,
    ``1 / A = dc_gain`` and ``wb`` chosen so that ``|W(j crossover)| = 1``
    (Skogestad & Postlethwaite 2005, eq. 2.105: ``|S| < 1 / |W|`` then bounds
    the peak of S by ``M`` and its low-frequency level by ``A``).  Requires
    ``dc_gain > 1 > hf_gain``.

    Examples
    --------
    >>> import control
    >>> w = low_pass(1e3, 10.0, 0.5)
    >>> round(float(abs(control.evalfr(w, 10j))), 9), round(float(control.dcgain(w)), 6)
    (1.0, 1000.0)
    """
    _positive(dc_gain=dc_gain, crossover=crossover, hf_gain=hf_gain)
    if not dc_gain > 1.0 > hf_gain:
        raise WeightError(f"a low-pass weight needs dc_gain > 1 > hf_gain, got "
                          f"dc_gain={dc_gain!r}, hf_gain={hf_gain!r}")
    return _first_order(dc_gain, crossover, hf_gain, name)


def high_pass(dc_gain: float, crossover: float, hf_gain: float, name: str = "W_U"):
    """First-order weight rising from ``dc_gain`` to ``hf_gain``, 1 at ``crossover``.

    The shape of :func:`low_pass` turned over (S&P 2005 eq. 2.105 inverted,
    the usual weight on KS or T).  Requires ``dc_gain < 1 < hf_gain``.

    Examples
    --------
    >>> import control
    >>> w = high_pass(0.01, 100.0, 10.0)
    >>> round(float(abs(control.evalfr(w, 100j))), 9), round(float(control.dcgain(w)), 6)
    (1.0, 0.01)
    """
    _positive(dc_gain=dc_gain, crossover=crossover, hf_gain=hf_gain)
    if not dc_gain < 1.0 < hf_gain:
        raise WeightError(f"a high-pass weight needs dc_gain < 1 < hf_gain, got "
                          f"dc_gain={dc_gain!r}, hf_gain={hf_gain!r}")
    return _first_order(dc_gain, crossover, hf_gain, name)


def second_order(dc_gain: float, crossover: float, hf_gain: float, name: str = "W_P"):
    """The square of a first-order low-pass weight: a 40 dB/decade slope.

    ``W(s) = ((s / M^(1/2) + wb) / (s + wb A^(1/2)))^2`` (S&P 2005 eq. 2.106
    with n = 2), ``|W(j crossover)| = 1``.

    Examples
    --------
    >>> import control
    >>> w = second_order(1e4, 10.0, 0.25)
    >>> w.nstates, round(float(abs(control.evalfr(w, 10j))), 9)
    (2, 1.0)
    """
    import control

    first = low_pass(np.sqrt(dc_gain), crossover, np.sqrt(hf_gain), name)
    return control.ss(control.series(first, first), name=name)


def shaping(gain: float, integral: float, lead: float | None = None,
            lag: float | None = None, name: str = "W1"):
    """Loop-shaping pre-compensator ``gain (s + integral)/s [(s/lead + 1)/(s/lag + 1)]``.

    The PI(-lead) shape of a Glover-McFarlane design (McFarlane & Glover
    1990; S&P 2005, section 9.4.2, step 2): integral action below
    ``integral`` rad/s, a lead between ``lead`` and ``lag``.  Its pole at
    s = 0 is intended (the shaped plant may have poles on the axis); it is
    therefore not a weight in the sense of :func:`check_weight`.

    Examples
    --------
    >>> import control
    >>> w = shaping(100.0, 5.0, 20.0, 200.0)
    >>> w.nstates, round(float(abs(control.evalfr(w, 1e6j))), 1)
    (2, 1000.0)
    """
    _positive(gain=gain, integral=integral)
    num, den = np.array([gain, gain * integral]), np.array([1.0, 0.0])
    if (lead is None) != (lag is None):
        raise WeightError("give both lead and lag, or neither")
    if lead is not None:
        _positive(lead=lead, lag=lag)
        num, den = np.polymul(num, [1.0 / lead, 1.0]), np.polymul(den, [1.0 / lag, 1.0])
    return _ss(num, den, name)


def check_weight(W, name: str = "weight", allow_integrator: bool = False):
    """Return ``W`` as a python-control ``StateSpace`` after checking it can be used.

    Raises :class:`WeightError` naming the problem: not SISO, not proper
    (more zeros than poles), unstable (a pole with Re >= 0; with
    ``allow_integrator`` poles at s = 0 are accepted), NaN or infinite
    coefficients.

    Examples
    --------
    >>> import control
    >>> check_weight(control.tf([1.0], [1.0, 1.0])).nstates
    1
    >>> check_weight(control.tf([1.0, 0.0, 1.0], [1.0, 1.0]), "W_P")
    Traceback (most recent call last):
    ...
    robustdesign.design.weights.WeightError: W_P is not proper: numerator degree 2 > denominator degree 1
    """
    import control

    if np.isscalar(W):
        return constant(float(W), name)
    if isinstance(W, control.TransferFunction):
        if W.ninputs != 1 or W.noutputs != 1:
            raise WeightError(f"{name} must be SISO, got {W.noutputs}x{W.ninputs}")
        num, den = (np.trim_zeros(np.atleast_1d(np.squeeze(c)), "f") for c in
                    (W.num[0][0], W.den[0][0]))
        if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
            raise WeightError(f"{name} has NaN or infinite coefficients")
        if len(num) > len(den):
            raise WeightError(f"{name} is not proper: numerator degree {len(num) - 1} > "
                              f"denominator degree {len(den) - 1}")
        W = control.ss(W)
    if not isinstance(W, control.StateSpace):
        raise WeightError(f"{name} must be a number or a python-control system, got "
                          f"{type(W).__name__}")
    if W.ninputs != 1 or W.noutputs != 1:
        raise WeightError(f"{name} must be SISO, got {W.noutputs}x{W.ninputs}")
    if W.dt not in (0, None):
        raise WeightError(f"{name} must be continuous (dt = 0), got dt = {W.dt}")
    mats = [np.asarray(M, dtype=float) for M in (W.A, W.B, W.C, W.D)]
    if not all(np.all(np.isfinite(M)) for M in mats):
        raise WeightError(f"{name} has NaN or infinite coefficients")
    p = np.linalg.eigvals(mats[0]) if W.nstates else np.zeros(0)
    scale = max(1.0, float(np.max(np.abs(p), initial=0.0)))
    at_zero = np.abs(p) <= INTEGRATOR_TOL * scale
    bad = p[(p.real >= -HALF_PLANE_TOL * scale) & ~(at_zero & allow_integrator)]
    if bad.size:
        raise WeightError(f"{name} is unstable: pole(s) at {np.round(bad, 6).tolist()} "
                          f"(a weight must have all poles in Re s < 0)")
    return W
