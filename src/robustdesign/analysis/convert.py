"""Controller algebra on :class:`~robustdesign.controller.DiscreteController`.

Everything a design needs between "a continuous controller on paper" and "the
discrete controller the evaluator runs":

========================  ====================================================
``series``, ``parallel``  interconnections of controllers, python-control
``feedback``              systems and plant models (``FamilyMember``: its
``loop``                  sampled torque -> delayed measurement channel)
``c2d``, ``d2c``          Tustin (optionally pre-warped), matched pole-zero,
                          ZOH; and back
``balanced_truncation``   order reduction, H-infinity error bound reported
``minimal_realization``   remove uncontrollable/unobservable states
``poles``, ``zeros``,     the usual queries, for any of the accepted types
``order``, ``freqresp``
========================  ====================================================

Accepted systems: ``DiscreteController``, python-control ``StateSpace`` /
``TransferFunction``, and ``FamilyMember`` (its ``u -> y`` channel of
``.discrete``, the one-sample delay included).  A result is a
``DiscreteController`` when every operand is one (SISO controllers stay
controllers), otherwise a python-control ``StateSpace``; continuous systems
are python-control ``StateSpace`` objects.  python-control forbids "." in
system names, so names handed to it have "_" for ".".
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from .._tolerances import REAL_AXIS_TOL
from ..controller import DiscreteController
from ._response import grid_points, ss_response
from ..sampled import zoh
from .family import FamilyMember
from .zeros import transmission_zeros

__all__ = ["as_statespace", "series", "parallel", "feedback", "loop", "c2d", "d2c",
           "tustin", "tustin_inverse", "tustin_polynomial", "tustin_alpha", "cascade",
           "transmission_zeros", "balanced_truncation", "Reduction", "minimal_realization",
           "poles", "zeros", "order", "freqresp", "fractional_delay"]

C2D_METHODS = ("tustin", "matched", "zoh")

#: A continuous zero or pole closer than this (rad/s) to s = 0 is at the origin: the
#: matched map then equates the gains at a low frequency instead of at dc.
ORIGIN_TOL = 1e-9
#: Largest relative imaginary part a real matrix logarithm may carry (rounding).
REAL_LOG_TOL = 1e-9
#: ``fractional_delay``: a delay within this of an integer number of samples is that integer.
INTEGER_DELAY_TOL = 1e-12
#: Tustin ``d2c``: ``|det(A + I)|`` below this is a pole at ``z = -1`` (``s = infinity``).
TUSTIN_SINGULAR_TOL = 1e-12
#: Matched ``d2c``: a discrete pole or zero of modulus below this is at ``z = 0``.
Z_ORIGIN_TOL = 1e-12
#: Matched ``d2c``: a zero within this of ``z = -1`` came from ``s = infinity`` (dropped).
MINUS_ONE_TOL = 1e-6


# -- conversions between the accepted types ---------------------------------------
def _safe(name: str) -> str:
    return str(name).replace(".", "_")


def as_statespace(sys):
    """The python-control ``StateSpace`` of any accepted system (module docstring).

    Examples
    --------
    >>> c = DiscreteController.from_tf([1.0, 0.5], [1.0, -0.5], 0.0005, name="lead v1.2")
    >>> s = as_statespace(c)
    >>> s.nstates, s.dt, s.name
    (1, 0.0005, 'lead v1_2')
    """
    import control

    if isinstance(sys, DiscreteController):
        return control.ss(np.array(sys.A), np.array(sys.B), np.array(sys.C),
                          np.array(sys.D), sys.dt, name=_safe(sys.name))
    if isinstance(sys, FamilyMember):
        d = sys.discrete
        return control.ss(d.A, d.B[:, :1], d.C[:1], d.D[:1, :1], d.dt, name=_safe(sys.name))
    if isinstance(sys, control.TransferFunction):
        return control.ss(sys)
    if isinstance(sys, control.StateSpace):
        return sys
    if np.isscalar(sys) and np.isreal(sys):
        return control.ss([], [], [], [[float(sys)]])
    raise TypeError(f"expected a DiscreteController, FamilyMember or python-control "
                    f"system, got {type(sys).__name__}")


def _to_controller(ss, name: str) -> DiscreteController:
    return DiscreteController(ss.A, ss.B, ss.C, ss.D, ss.dt, name)


def _combine(op, systems, name):
    import control

    if not systems:
        raise ValueError("at least one system is needed")
    all_ctrl = all(isinstance(s, DiscreteController) for s in systems)
    dts = {s.dt for s in systems if isinstance(s, DiscreteController)}
    if len(dts) > 1:
        raise ValueError(f"controllers with different sample times {sorted(dts)}")
    out = as_statespace(systems[0])
    for s in systems[1:]:
        out = op(out, as_statespace(s))
    if all_ctrl:
        return _to_controller(out, name or " * ".join(s.name for s in systems))
    return control.ss(out.A, out.B, out.C, out.D, out.dt, name=_safe(name) if name else None)


# -- interconnections -----------------------------------------------------------
def cascade(first: DiscreteController, second: DiscreteController,
            name: str = "controller") -> DiscreteController:
    """``second(z) first(z)`` of two SISO controllers, states ``[first; second]``.

    ``A = [[Aa, 0], [Bb Ca, Ab]]``, ``B = [Ba; Bb Da]``, ``C = [Db Ca, Cb]``,
    ``D = Db Da``: the same matrices as python-control's ``series`` (tested),
    without its overhead, for the tuner's inner loop; :func:`series` uses it
    for controllers.

    Examples
    --------
    >>> a = DiscreteController.from_tf([2.0], [1.0], 1.0)
    >>> b = DiscreteController.from_tf([1.0, 0.0], [1.0, -0.5], 1.0)
    >>> round(cascade(a, b).dc_gain(), 6)
    4.0
    """
    Aa, Ba, Ca, Da = first.A, first.B, first.C, first.D
    Ab, Bb, Cb, Db = second.A, second.B, second.C, second.D
    na, nb = first.order, second.order
    A = np.block([[Aa, np.zeros((na, nb))], [Bb @ Ca, Ab]])
    B = np.vstack([Ba, Bb @ Da])
    C = np.hstack([Db @ Ca, Cb])
    return DiscreteController(A, B, C, Db @ Da, first.dt, name)


def series(*systems, name: str | None = None):
    """Cascade: the signal passes ``systems[0]`` first, then ``systems[1]``, ...

    Parameters
    ----------
    *systems : DiscreteController, FamilyMember or python-control system
    name : str, optional
        Name of the result.

    Examples
    --------
    Two first-order sections give a second-order controller with the product
    response:

    >>> a = DiscreteController.from_tf([1.0, -0.9], [1.0, -0.5], 0.0005)
    >>> b = DiscreteController.from_tf([2.0], [1.0, 0.1], 0.0005)
    >>> c = series(a, b)
    >>> c.order, bool(np.isclose(c.freqresp([100.0])[0],
    ...                          a.freqresp([100.0])[0] * b.freqresp([100.0])[0]))
    (2, True)
    """
    systems = list(systems)
    if len(systems) > 1 and all(isinstance(x, DiscreteController) for x in systems):
        if len({x.dt for x in systems}) > 1:
            raise ValueError(f"controllers with different sample times "
                             f"{sorted({x.dt for x in systems})}")
        out = systems[0]
        for x in systems[1:]:
            out = cascade(out, x)
        return out.with_name(name or " * ".join(x.name for x in systems))
    import control

    return _combine(lambda x, y: control.series(x, y), systems, name)


def parallel(*systems, name: str | None = None):
    """Sum of the systems' outputs for a common input.

    Examples
    --------
    >>> p = DiscreteController.from_tf([3.0], [1.0], 0.0005)
    >>> i = DiscreteController.from_tf([0.1, 0.0], [1.0, -1.0], 0.0005)
    >>> pi = parallel(p, i, name="PI")
    >>> w = [10.0]
    >>> pi.name, pi.order, bool(np.isclose(pi.freqresp(w), p.freqresp(w) + i.freqresp(w))[0])
    ('PI', 1, True)
    """
    import control

    return _combine(lambda x, y: control.parallel(x, y), list(systems), name)


def feedback(forward, backward=1.0, sign: int = -1, name: str | None = None):
    """Closed loop ``forward / (1 - sign * forward * backward)`` (default negative).

    Parameters
    ----------
    forward, backward : system
        Forward path and feedback path (a number is a static gain).
    sign : {-1, +1}
        Sign of the feedback.
    name : str, optional
        Name of the result.

    Examples
    --------
    The sampled complementary sensitivity of the reference PID on the
    nominal model at k1_low, ``T = L / (1 + L)`` with ``L = C G z^-1``:

    >>> from robustdesign import reference_pid
    >>> from robustdesign.analysis import PlantFamily
    >>> m = PlantFamily.from_benchmark(sets=("nom",))[0]
    >>> T = feedback(loop(reference_pid(), m))
    >>> T.nstates, bool(np.abs(T.poles()).max() < 1)
    (11, True)
    """
    import control

    if sign not in (-1, 1):
        raise ValueError(f"sign must be -1 (negative feedback) or +1, got {sign!r}")
    systems = [forward] if np.isscalar(backward) else [forward, backward]

    def op(f, b):
        return control.feedback(f, b, sign=sign)

    if np.isscalar(backward):
        g = as_statespace(forward)
        out = control.feedback(g, float(backward), sign=sign)
        if isinstance(forward, DiscreteController):
            return _to_controller(out, name or f"feedback({forward.name})")
        return out
    return _combine(op, systems, name)


def loop(ctrl, member: FamilyMember, name: str | None = None):
    """The loop transfer ``L(z) = C(z) G(z) z^-d`` broken at the plant input.

    With the benchmark's ``u = C e``, ``e = -y``, the loop is negative
    feedback around ``L``: ``S = 1 / (1 + L)``, ``T = L / (1 + L)``.

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> from robustdesign.analysis import PlantFamily
    >>> m = PlantFamily.from_benchmark(sets=("nom",))[0]
    >>> L = loop(reference_pid(), m)
    >>> L.nstates, L.dt
    (11, 0.0005)
    """
    if not isinstance(member, FamilyMember):
        raise TypeError(f"loop() needs a FamilyMember as plant, got {type(member).__name__}")
    return series(member, ctrl, name=name or f"L {getattr(ctrl, 'name', '')} {member.name}")


def fractional_delay(samples: float, h: float, order: int | None = None,
                     name: str | None = None) -> DiscreteController:
    """Thiran all-pass approximation of a delay of ``samples`` (not necessarily whole).

    ``H(z) = z^-N A(z^-1) / A(z)``, ``A(z) = sum_k a_k z^-k``,
    ``a_k = (-1)^k binom(N, k) prod_{n=0}^{N} (D - N + n) / (D - N + k + n)``
    (Thiran 1971; Valimaki & Laakso, *Principles of fractional delay
    filters*, 2000, eq. 35): unit gain at every frequency and a maximally flat
    group delay ``D`` at DC; stable for ``D > N - 1``.  The default order is
    ``N = max(1, round(D))``.  A whole ``D`` gives exactly ``z^-D``.

    Parameters
    ----------
    samples : float
        Delay ``D`` in samples (>= 0).
    h : float
        Sample time (s).
    order : int, optional
        Filter order ``N``.
    name : str, optional

    Examples
    --------
    >>> d = fractional_delay(2.5, 0.0005)
    >>> w = 100.0                                     # rad/s, w h = 0.05
    >>> g = d.freqresp([w])[0]
    >>> round(float(abs(g)), 12), round(float(-np.angle(g) / (w * 0.0005)), 6)
    (1.0, 2.5)
    """
    D = float(samples)
    if not (math.isfinite(D) and D >= 0):
        raise ValueError(f"the delay must be a finite number of samples >= 0, got {samples!r}")
    N = max(1, int(round(D))) if order is None else int(order)
    if N < 0 or (N > 0 and not D > N - 1):
        raise ValueError(f"a Thiran filter of order {N} is stable only for delays above "
                         f"{N - 1} samples, got {D}")
    label = name or f"delay {D:g} samples"
    if abs(D - round(D)) < INTEGER_DELAY_TOL and (order is None or N == round(D)):
        den = np.zeros(N + 1)
        den[0] = 1.0
        return DiscreteController.from_tf([1.0], den, h, label)
    a = np.array([(-1) ** k * math.comb(N, k)
                  * np.prod([(D - N + n) / (D - N + k + n) for n in range(N + 1)])
                  for k in range(N + 1)])
    return DiscreteController.from_tf(a[::-1], a, h, label)


# -- continuous <-> discrete ------------------------------------------------------
def _continuous_ss(sys):
    import control

    if isinstance(sys, tuple) and len(sys) == 2:
        sys = control.tf(*sys)
    if not isinstance(sys, (control.StateSpace, control.TransferFunction)):
        raise TypeError(f"expected a continuous python-control system or (num, den), "
                        f"got {type(sys).__name__}")
    if sys.dt not in (0, None):
        raise ValueError(f"expected a continuous-time system (dt = 0), got dt = {sys.dt}")
    sys = control.ss(sys)
    if sys.ninputs != 1 or sys.noutputs != 1:
        raise ValueError("a SISO system is needed")
    return sys


def tustin_alpha(h: float, prewarp: float | None = None) -> float:
    """Tustin's ``s = alpha (z - 1) / (z + 1)``: ``alpha = 2 / h``, or ``w0 / tan(w0 h / 2)``
    pre-warped at ``w0`` (Franklin, Powell & Workman, section 6.3.2).

    Examples
    --------
    >>> tustin_alpha(0.0005), round(tustin_alpha(0.0005, 2000.0), 3)
    (4000.0, 3660.975)
    """
    if prewarp is None or prewarp == 0:
        return 2.0 / h
    if not 0 < prewarp < math.pi / h:
        raise ValueError(f"prewarp frequency must lie in (0, pi/h) = (0, {math.pi / h:g}) "
                         f"rad/s, got {prewarp!r}")
    return prewarp / math.tan(prewarp * h / 2)


def tustin(A, B, C, D, alpha: float):
    """The Tustin map ``s = alpha (z - 1) / (z + 1)`` of a continuous (MIMO) state space.

    The balanced form (Al-Saggaf & Franklin 1987): with ``M = (alpha I - A)^-1``,
    ``Ad = M (alpha I + A)``, ``Bd = sqrt(2 alpha) M B``, ``Cd = sqrt(2 alpha) C M``,
    ``Dd = D + C M B``.  The one forward bilinear map of the package
    (:func:`c2d`); :func:`tustin_inverse` is its inverse and
    :func:`tustin_polynomial` the same map on transfer-function polynomials.

    Examples
    --------
    >>> Ad, Bd, Cd, Dd = tustin(np.array([[-1.0]]), np.eye(1), np.eye(1), np.zeros((1, 1)), 4.0)
    >>> round(float(Ad[0, 0]), 6)           # (4 - 1) / (4 + 1)
    0.6
    """
    A, B, C, D = (np.atleast_2d(np.asarray(X, dtype=float)) for X in (A, B, C, D))
    n = A.shape[0]
    M = np.linalg.inv(alpha * np.eye(n) - A)
    r = math.sqrt(2 * alpha)
    return M @ (alpha * np.eye(n) + A), r * M @ B, r * C @ M, D + C @ M @ B


def tustin_inverse(A, B, C, D, alpha: float):
    """The inverse Tustin map ``z = (alpha + s) / (alpha - s)`` of a discrete (MIMO) system.

    With ``P = (A + I)^-1``: ``Aw = alpha I - 2 alpha P``, ``Bw = sqrt(2 alpha) P B``,
    ``Cw = sqrt(2 alpha) C P``, ``Dw = D - C P B`` (Franklin, Powell & Workman,
    *Digital Control of Dynamic Systems*, section 6.3.1), the inverse of
    :func:`tustin` (:func:`d2c`, and the w-plane of the H-infinity design).

    Raises
    ------
    ValueError
        A pole at z = -1 (it maps to s = infinity).

    Examples
    --------
    >>> X = tustin(np.array([[-1.0]]), np.eye(1), np.eye(1), np.zeros((1, 1)), 4.0)
    >>> round(float(tustin_inverse(*X, 4.0)[0][0, 0]), 12)
    -1.0
    """
    A, B, C, D = (np.atleast_2d(np.asarray(X, dtype=float)) for X in (A, B, C, D))
    n = A.shape[0]
    P = A + np.eye(n)
    if abs(np.linalg.det(P)) < TUSTIN_SINGULAR_TOL:
        raise ValueError("Tustin d2c: a pole at z = -1 maps to s = infinity")
    Pinv = np.linalg.inv(P)
    r = math.sqrt(2 * alpha)
    return alpha * np.eye(n) - 2 * alpha * Pinv, r * Pinv @ B, r * C @ Pinv, D - C @ Pinv @ B


def tustin_polynomial(num, den, alpha: float) -> tuple[np.ndarray, np.ndarray]:
    """The Tustin map ``s = alpha (z - 1) / (z + 1)`` of a transfer function's polynomials.

    With ``n = max(deg num, deg den)``, ``b(s) = sum_k b_k s^k`` becomes
    ``sum_k b_k alpha^k (z - 1)^k (z + 1)^(n - k)`` (numerator and
    denominator both multiplied by ``(z + 1)^n``; Franklin, Powell & Workman,
    *Digital Control of Dynamic Systems*, eq. 6.14), not normalized.  The
    polynomial twin of :func:`tustin`, for the searches that map thousands of
    low-order prototypes (the QFT shaper, the tuner's structures).

    The terms are summed from the highest power of s down, each
    ``b_k alpha^k`` formed by repeated multiplication, so the rounding is
    that of writing the sums out by hand (``b2 c c + b1 c + b0`` for a
    second-order section), which the shipped tuned controllers were built
    with.

    Parameters
    ----------
    num, den : array_like
        Coefficients in descending powers of s; ``deg num <= deg den``.
    alpha : float
        ``2 / h``, or ``w0 / tan(w0 h / 2)`` pre-warped at ``w0``.

    Returns
    -------
    numz, denz : ndarray
        Coefficients in descending powers of z, both of length ``n + 1``.

    Examples
    --------
    An integrator ``1/s`` at h = 0.5 ms is ``(h/2) (z + 1) / (z - 1)``:

    >>> numz, denz = tustin_polynomial([1.0], [1.0, 0.0], 4000.0)
    >>> numz, denz
    (array([1., 1.]), array([ 4000., -4000.]))
    """
    b = np.atleast_1d(np.asarray(num, dtype=float))
    a = np.atleast_1d(np.asarray(den, dtype=float))
    if b.ndim != 1 or a.ndim != 1 or b.size > a.size:
        raise ValueError(f"tustin_polynomial needs 1-D coefficients with deg num <= deg den, "
                         f"got {b.size - 1} over {a.size - 1}")
    n = a.size - 1
    b = np.concatenate([np.zeros(a.size - b.size), b])
    basis = [np.convolve(_power((1.0, -1.0), n - i), _power((1.0, 1.0), i)) for i in range(n + 1)]

    def subst(p):
        out = np.zeros(n + 1)
        for i in range(n + 1):          # p[i] multiplies s^(n - i)
            term = p[i]
            for _ in range(n - i):
                term = term * alpha
            out = out + basis[i] * term
        return out

    return subst(b), subst(a)


def _power(p, k: int) -> np.ndarray:
    """Coefficients of ``p(z)^k``."""
    out = np.array([1.0])
    for _ in range(k):
        out = np.convolve(out, p)
    return out


def c2d(sys, h: float, method: str = "tustin", prewarp: float | None = None,
        name: str = "controller") -> DiscreteController:
    """Discretize a continuous SISO controller at sample time ``h``.

    Parameters
    ----------
    sys : python-control system (dt = 0) or (num, den) in descending powers of s
    h : float
        Sample time (s).
    method : {"tustin", "matched", "zoh"}
        Tustin (bilinear, Franklin-Powell-Workman eq. 6.15; ``prewarp`` makes
        it exact at that frequency, eq. 6.29), matched pole-zero (eq. 6.33:
        ``z = exp(s h)``, zeros at infinity to ``z = -1``, gain matched at DC
        or, with a pole or zero at s = 0, at ``omega = 1e-3 pi / h``), or ZOH
        (eq. 4.58).
    prewarp : float, optional
        Pre-warping frequency (rad/s), Tustin only.
    name : str
        Name of the result.

    Returns
    -------
    DiscreteController

    Examples
    --------
    A pre-warped Tustin lead matches the continuous response at its warp
    frequency exactly:

    >>> import control
    >>> lead = control.tf([1 / 50, 1], [1 / 500, 1])
    >>> c = c2d(lead, 0.0005, prewarp=1000.0)
    >>> bool(np.isclose(c.freqresp([1000.0])[0], lead(1000j)))
    True
    """
    if not h > 0:
        raise ValueError(f"sample time must be positive, got {h!r}")
    if method not in C2D_METHODS:
        raise ValueError(f"unknown method {method!r}; use one of {C2D_METHODS}")
    if prewarp is not None and method != "tustin":
        raise ValueError("prewarp applies to the Tustin method only")
    s = _continuous_ss(sys)
    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (s.A, s.B, s.C, s.D))
    n = A.shape[0]
    if method == "zoh":
        if n == 0:
            return DiscreteController(A, B, C, D, h, name)
        Ad, Bd = zoh(A, B, h)
        return DiscreteController(Ad, Bd, C, D, h, name)
    if method == "matched":
        return _matched_c2d(s, h, name)
    alpha = tustin_alpha(h, prewarp)
    if n == 0:
        return DiscreteController(A, B, C, D, h, name)
    return DiscreteController(*tustin(A, B, C, D, alpha), h, name)


def _zpk(A, B, C, D):
    """Zeros and poles of a SISO state-space model."""
    p = np.linalg.eigvals(A) if A.size else np.zeros(0, complex)
    z = _zeros_ss(A, B, C, D)
    return z, p


def _matched_c2d(s, h, name):
    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (s.A, s.B, s.C, s.D))
    z_s, p_s = _zpk(A, B, C, D)
    if p_s.size == 0:
        return DiscreteController(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), D,
                                  h, name)
    zd = np.concatenate([np.exp(z_s * h), -np.ones(p_s.size - z_s.size)])
    pd = np.exp(p_s * h)
    num, den = np.real(np.poly(zd)), np.real(np.poly(pd))
    singular = np.any(np.abs(z_s) < ORIGIN_TOL) or np.any(np.abs(p_s) < ORIGIN_TOL)
    w = 1e-3 * math.pi / h if singular else 0.0
    gc = ss_response(A, B, C, D, [1j * w])[0, 0, 0]
    zz = np.exp(1j * w * h)
    gd = np.polyval(num, zz) / np.polyval(den, zz)
    k = abs(gc) / abs(gd) * (1 if np.real(gc / gd) >= 0 else -1)
    return DiscreteController.from_tf(k * num, den, h, name)


def d2c(ctrl: DiscreteController, method: str = "tustin", prewarp: float | None = None):
    """The continuous system whose :func:`c2d` with ``method`` is ``ctrl``.

    Parameters
    ----------
    ctrl : DiscreteController
    method : {"tustin", "matched", "zoh"}
        As in :func:`c2d`; ZOH inverts by the matrix logarithm of
        ``[[Ad, Bd], [0, I]]`` (needs no poles on the negative real axis),
        Tustin by the inverse bilinear map (needs no pole at z = -1).
    prewarp : float, optional
        Tustin pre-warping frequency (rad/s).

    Returns
    -------
    control.StateSpace
        Continuous (dt = 0).

    Examples
    --------
    >>> import control
    >>> g = control.tf([100.0], [1.0, 20.0])
    >>> back = d2c(c2d(g, 0.0005, "zoh"), "zoh")
    >>> bool(np.isclose(control.evalfr(back, 30j), g(30j)))
    True
    """
    import control

    if not isinstance(ctrl, DiscreteController):
        raise TypeError(f"d2c needs a DiscreteController, got {type(ctrl).__name__}")
    if method not in C2D_METHODS:
        raise ValueError(f"unknown method {method!r}; use one of {C2D_METHODS}")
    h, n = ctrl.dt, ctrl.order
    Ad, Bd, Cd, Dd = (np.array(M) for M in (ctrl.A, ctrl.B, ctrl.C, ctrl.D))
    if n == 0:
        return control.ss([], [], [], Dd)
    if method == "zoh":
        E = np.block([[Ad, Bd], [np.zeros((1, n)), np.eye(1)]])
        if np.any((np.abs(np.linalg.eigvals(Ad).imag) < REAL_AXIS_TOL)
                  & (np.linalg.eigvals(Ad).real <= 0)):
            raise ValueError("ZOH d2c: a pole on the negative real axis (or at 0) has no "
                             "continuous counterpart")
        import scipy.linalg  # here: an evaluation imports this package, not scipy
        L = scipy.linalg.logm(E) / h
        if np.abs(L.imag).max() > REAL_LOG_TOL * max(1.0, np.abs(L).max()):
            raise ValueError("ZOH d2c: the matrix logarithm is not real")
        L = L.real
        return control.ss(L[:n, :n], L[:n, n:], Cd, Dd)
    if method == "matched":
        return _matched_d2c(ctrl)
    alpha = tustin_alpha(h, prewarp)
    return control.ss(*tustin_inverse(Ad, Bd, Cd, Dd, alpha))


def _matched_d2c(ctrl):
    import control

    h = ctrl.dt
    z_d, p_d = _zpk(np.array(ctrl.A), np.array(ctrl.B), np.array(ctrl.C), np.array(ctrl.D))
    if np.any(np.abs(p_d) < Z_ORIGIN_TOL) or np.any(np.abs(z_d) < Z_ORIGIN_TOL):
        raise ValueError("matched d2c: a pole or zero at z = 0 has no continuous counterpart")
    keep = np.abs(z_d + 1) > MINUS_ONE_TOL           # zeros at -1 came from s = infinity
    zs, ps = np.log(z_d[keep].astype(complex)) / h, np.log(p_d.astype(complex)) / h
    num, den = np.real(np.poly(zs)), np.real(np.poly(ps))
    singular = np.any(np.abs(zs) < ORIGIN_TOL) or np.any(np.abs(ps) < ORIGIN_TOL)
    w = 1e-3 * math.pi / h if singular else 0.0
    gd = ctrl.freqresp([w])[0]
    gc = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    k = abs(gd) / abs(gc) * (1 if np.real(gd / gc) >= 0 else -1)
    return control.ss(control.tf(k * num, den))


# -- order reduction ----------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Reduction:
    """Result of :func:`balanced_truncation`.

    Attributes
    ----------
    controller : DiscreteController
        The reduced controller.
    original : DiscreteController
    hsv : ndarray
        Hankel singular values of the stable part, descending.
    n_unstable : int
        Poles on or outside the unit circle (kept exactly, not reduced).
    bound : float
        ``2 * sum`` of the discarded Hankel singular values: an upper bound of
        ``max_omega |C(e^{j w h}) - C_r(e^{j w h})|`` (Enns 1984; Al-Saggaf
        and Franklin 1987 for discrete time).

    Examples
    --------
    >>> c = DiscreteController.from_tf([1.0, 0.2, 0.01], [1.0, -0.9, 0.2], 0.0005)
    >>> r = balanced_truncation(c, 1)
    >>> r.controller.order, r.n_unstable, r.hsv.size
    (1, 0, 2)
    """

    controller: DiscreteController
    original: DiscreteController
    hsv: np.ndarray
    n_unstable: int
    bound: float

    def __str__(self) -> str:
        hs = ", ".join(f"{s:.3g}" for s in self.hsv)
        return (f"balanced truncation of {self.original.name!r}: order "
                f"{self.original.order} -> {self.controller.order} "
                f"({self.n_unstable} unstable kept)\n"
                f"  Hankel singular values: {hs}\n"
                f"  H-infinity error bound 2*sum(discarded) = {self.bound:.4g}")


def _stable_split(A, B, C, tol):
    """Similarity that block-diagonalizes A into |z| < 1 - tol and the rest."""
    n = A.shape[0]
    import scipy.linalg  # here: an evaluation imports this package, not scipy
    T, U, k = scipy.linalg.schur(A, output="real", sort=lambda x, y: np.hypot(x, y) < 1 - tol)
    if k in (0, n):
        return (A, B, C, np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0))) if k == n \
            else (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), A, B, C)
    A11, A12, A22 = T[:k, :k], T[:k, k:], T[k:, k:]
    X = scipy.linalg.solve_sylvester(A11, -A22, -A12)   # A11 X - X A22 + A12 = 0
    V = U @ np.block([[np.eye(k), X], [np.zeros((n - k, k)), np.eye(n - k)]])
    Vinv = np.linalg.inv(V)
    Bt, Ct = Vinv @ B, C @ V
    return A11, Bt[:k], Ct[:, :k], A22, Bt[k:], Ct[:, k:]


def _balanced_truncate(A, B, C, r):
    """Square-root balanced truncation of a stable discrete system to order r."""
    import scipy.linalg  # here: an evaluation imports this package, not scipy
    P = scipy.linalg.solve_discrete_lyapunov(A, B @ B.T)
    Q = scipy.linalg.solve_discrete_lyapunov(A.T, C.T @ C)
    Lp = _psd_factor(P)
    Lq = _psd_factor(Q)
    U, s, Vt = np.linalg.svd(Lq.T @ Lp)
    if r == 0:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), s
    S = np.diag(s[:r] ** -0.5)
    Tl = S @ U[:, :r].T @ Lq.T
    Tr = Lp @ Vt[:r].T @ S
    return Tl @ A @ Tr, Tl @ B, C @ Tr, s


def _psd_factor(P):
    """``L`` with ``P = L L^T`` for a symmetric positive semidefinite ``P``."""
    w, V = np.linalg.eigh((P + P.T) / 2)
    return V * np.sqrt(np.clip(w, 0, None))


def _slicot_truncation(ctrl: DiscreteController, order: int, name, tol: float) -> Reduction:
    """:func:`balanced_truncation` by SLICOT AB09MD (square-root balance & truncate)."""
    from slycot import ab09md
    from slycot.exceptions import SlycotResultWarning

    n = ctrl.order
    A, B, C = (np.array(M, dtype=float) for M in (ctrl.A, ctrl.B, ctrl.C))
    nu = int(np.sum(np.abs(np.linalg.eigvals(A)) >= 1 - tol)) if n else 0
    if not (isinstance(order, (int, np.integer)) and nu <= order <= n):
        raise ValueError(f"order must be an integer between the number of unstable poles "
                         f"({nu}) and the controller's order ({n}), got {order!r}")
    with warnings.catch_warnings():      # nr above the minimal order: AB09MD lowers it
        warnings.simplefilter("ignore", SlycotResultWarning)
        nr, Ar, Br, Cr, ns, hsv = ab09md("D", "B", "N", n, 1, 1, A.copy(), B.copy(), C.copy(),
                                         alpha=1 - tol, nr=int(order))
        if order == nu and n > nu:       # the whole stable part discarded: AB09MD returns
            hsv = ab09md("D", "B", "N", n, 1, 1, A, B, C,   # early, without its Hankel
                         alpha=1 - tol, nr=None)[5]          # values; ask for them alone
    red = DiscreteController(Ar[:nr, :nr], Br[:nr], Cr[:, :nr], ctrl.D, ctrl.dt,
                             name or f"{ctrl.name} (order {order})")
    hsv = np.asarray(hsv[:ns], dtype=float)
    bound = 2.0 * float(np.sum(hsv[int(order) - (n - ns):]))
    return Reduction(red, ctrl, hsv, n - ns, bound)


def balanced_truncation(ctrl: DiscreteController, order: int, name: str | None = None,
                        tol: float = 1e-9, method: str = "slicot") -> Reduction:
    """Reduce ``ctrl`` to ``order`` states by balanced truncation.

    Poles with ``|z| >= 1 - tol`` (integrators, unstable poles) are split off
    and kept; the stable part is balanced (square-root method, Tombs and
    Postlethwaite 1987) and truncated.  The discarded Hankel singular values
    bound the error: ``||C - C_r||_inf <= 2 sum_{i > r} sigma_i`` (Enns 1984;
    Zhou, Doyle & Glover, *Robust and Optimal Control*, Thm 7.9).

    Parameters
    ----------
    ctrl : DiscreteController
    order : int
        Target order, at least the number of unstable poles.
    name : str, optional
        Name of the reduced controller.
    tol : float
        Margin inside the unit circle below which a pole counts as stable.
    method : {"slicot", "numpy"}
        ``"slicot"`` (default): SLICOT AB09MD through slycot, balance &
        truncate (square-root method) of the alpha-stable part of a discrete
        system with ``alpha = 1 - tol``, the unstable part kept; if the stable
        part is not minimal, AB09MD may return fewer states than asked.
        ``"numpy"``: the same square-root method written out here (Schur
        split, discrete Lyapunov Gramians, SVD), kept as the independent
        reference the tests compare AB09MD against (same Hankel singular
        values, transfer functions within the error bound).

    Returns
    -------
    Reduction

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> big = series(reference_pid(), DiscreteController.from_tf(
    ...     [0.2, 0.0], [1.0, -0.8], 0.0005))           # a 3rd-order controller
    >>> red = balanced_truncation(big, 2)
    >>> red.controller.order, red.n_unstable, bool(red.bound > 0)
    (2, 1, True)
    """
    if not isinstance(ctrl, DiscreteController):
        raise TypeError(f"balanced_truncation needs a DiscreteController, got "
                        f"{type(ctrl).__name__}")
    A, B, C, D = (np.array(M) for M in (ctrl.A, ctrl.B, ctrl.C, ctrl.D))
    if method == "slicot":
        return _slicot_truncation(ctrl, order, name, tol)
    if method != "numpy":
        raise ValueError(f"method must be 'numpy' or 'slicot', got {method!r}")
    As, Bs, Cs, Au, Bu, Cu = _stable_split(A, B, C, tol) if ctrl.order else (A, B, C, A, B, C)
    nu = Au.shape[0]
    if not (isinstance(order, (int, np.integer)) and nu <= order <= ctrl.order):
        raise ValueError(f"order must be an integer between the number of unstable poles "
                         f"({nu}) and the controller's order ({ctrl.order}), got {order!r}")
    Ar, Br, Cr, hsv = _balanced_truncate(As, Bs, Cs, int(order) - nu) if As.size else \
        (As, Bs, Cs, np.zeros(0))
    import scipy.linalg  # here: an evaluation imports this package, not scipy
    Af = scipy.linalg.block_diag(Ar, Au) if (Ar.size or Au.size) else np.zeros((0, 0))
    red = DiscreteController(Af, np.vstack([Br, Bu]), np.hstack([Cr, Cu]), D, ctrl.dt,
                             name or f"{ctrl.name} (order {order})")
    bound = 2.0 * float(np.sum(hsv[int(order) - nu:]))
    return Reduction(red, ctrl, hsv, nu, bound)


def minimal_realization(ctrl: DiscreteController, tol: float | None = None,
                        name: str | None = None) -> DiscreteController:
    """Remove uncontrollable and unobservable states (python-control ``minreal``).

    Parameters
    ----------
    ctrl : DiscreteController
    tol : float, optional
        Rank tolerance passed to SLICOT TB01PD via python-control.
    name : str, optional
        Name of the result (default: the controller's).

    Examples
    --------
    A pole cancelled by a zero disappears:

    >>> a = DiscreteController.from_tf([1.0, -0.5], [1.0, -0.2], 0.0005)
    >>> b = DiscreteController.from_tf([1.0], [1.0, -0.5], 0.0005)
    >>> series(a, b).order, minimal_realization(series(a, b)).order
    (2, 1)
    """
    import control

    if not isinstance(ctrl, DiscreteController):
        raise TypeError(f"minimal_realization needs a DiscreteController, got "
                        f"{type(ctrl).__name__}")
    if ctrl.order == 0:
        return ctrl
    m = control.minreal(as_statespace(ctrl), tol=tol, verbose=False)
    return DiscreteController(m.A, m.B, m.C, m.D, ctrl.dt, name or ctrl.name)


# -- queries ----------------------------------------------------------------------
def _zeros_ss(A, B, C, D):
    return transmission_zeros(A, B, C, D)


def poles(sys) -> np.ndarray:
    """Poles of any accepted system (eigenvalues of its A).

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> np.round(np.sort(poles(reference_pid()).real), 6)
    array([0.333333, 1.      ])
    """
    s = as_statespace(sys)
    return np.linalg.eigvals(s.A) if s.nstates else np.zeros(0, complex)


def zeros(sys) -> np.ndarray:
    """Transmission zeros of a SISO system (finite eigenvalues of its Rosenbrock pencil).

    Examples
    --------
    >>> c = DiscreteController.from_tf([2.0, -1.0], [1.0, -0.9], 0.0005)
    >>> np.round(zeros(c).real, 6)
    array([0.5])
    """
    s = sys if isinstance(sys, DiscreteController) else as_statespace(sys)
    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (s.A, s.B, s.C, s.D))
    if B.shape[1] != 1 or C.shape[0] != 1:
        raise ValueError("zeros() handles SISO systems")
    if A.size == 0:
        return np.zeros(0, complex)
    return _zeros_ss(A, B, C, D)


def order(sys) -> int:
    """Number of states.

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> order(reference_pid())
    2
    """
    return int(as_statespace(sys).nstates)


def freqresp(sys, omega) -> np.ndarray:
    """Complex response at ``omega`` (rad/s): ``G(e^{j w dt})`` or ``G(j w)``.

    Examples
    --------
    >>> import control
    >>> g = control.tf([1.0], [1.0, 1.0])
    >>> np.round(freqresp(g, [1.0]), 6)
    array([0.5-0.5j])
    """
    s = as_statespace(sys)
    if s.ninputs != 1 or s.noutputs != 1:
        raise ValueError("freqresp() handles SISO systems")
    return ss_response(s.A, s.B, s.C, s.D, grid_points(omega, s.dt or None))[:, 0, 0]
