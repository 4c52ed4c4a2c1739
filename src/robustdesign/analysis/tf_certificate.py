"""Guaranteed robust stability over a box of a plant of one's own with multilinear coefficients.

The loop is that of :func:`robustdesign.analysis.robust_stability` on a
:class:`~robustdesign.analysis.model_box.ModelBox` whose model function is a
:class:`~robustdesign.analysis.multilinear.MultilinearTF` ``P = N / D``
(strictly proper): ``P`` sampled by the ZOH at ``h``, its output delayed
``d`` samples, the discrete controller ``C(z)`` in negative feedback.  The
test is :mod:`robustdesign.analysis.zero_exclusion`'s, with the chain's
bounds replaced by bounds that hold for any such ``P``:

1. **Characteristic function** (same derivation): on the unit circle,
   ``G = h s^(1-m) D + Q N + E`` with ``Q`` the controller's factor
   (:class:`~robustdesign.analysis.zero_exclusion.ControllerFactor`) and
   ``E = s Q D sum_{k != 0} P(j w_k) / (j w_k)``, ``w_k = w + 2 pi k / h``
   (Franklin, Powell & Workman, eq. 6.37).  A closed-loop pole on the circle
   needs ``G = 0``.
2. **Mapping theorem.**  At a fixed frequency the coefficients, hence
   ``G_0 = G - E`` and its first-order model in ``w`` over an interval, are
   multilinear in the parameters and ``w``: their value set lies in the hull
   of the corner values (Barmish 1994, sec. 14.4).
3. **Bounds.**  Every coefficient ``c_k`` has ``|c_k| <= max_corners |c_k|``
   (``|c_k|`` is convex along each axis); ``|p^(j)(i w)| <= sum_k |c_k|
   k!/(k-j)! R^(k-j)`` for ``|w| <= R``.  With ``r = deg D - deg N >= 1``,
   ``Omega = pi/h``, the leading coefficient of ``D`` of one sign on the box
   and ``b = min |d_n| - sum_{k<n} max|d_k| Omega^(k-n) > 0``::

       |P(i w)| <= (a / b) |w|^-r  for |w| >= Omega,   a = sum_k max|n_k| Omega^(k - deg N),

   and ``sum_{k != 0} |w_k|^-(r+1) <= zeta(r + 1) (h/pi)^(r+1)`` for ``0 <= w
   <= pi/h`` (``|w_k| >= 2 pi k/h`` for ``k > 0``, ``>= (2|k| - 1) pi/h`` for
   ``k < 0``).
4. **Exclusion and branch and bound**: a direction ``u`` with the corners'
   ``min Re(u g) - delta |Re(u g')|`` above every bound proves ``G != 0`` on
   the item; failing items are halved in frequency, or along the parameter
   that moves the corner values most.
5. **Stability**: the nominal loop is stable (eigenvalues), its plant has no
   hidden unstable mode (``N`` and ``D`` share no root with ``Re s >= 0``),
   the plant's order is constant on the box, and no parameter puts a
   closed-loop pole on the circle (zero exclusion; Barmish sec. 7.2).

Assumed (and recorded): the assumptions of
:mod:`robustdesign.analysis.zero_exclusion` on LAPACK, the integrator and
the rounding of the corner values.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .._tolerances import DT_RTOL, TINY
from .model_box import ModelBox
from .multilinear import MultilinearTF
from .zero_exclusion import (LAPACK_TOL, ROUND_UP, ROUNDING, CertificateError, ControllerFactor,
                             poly_sup)

__all__ = ["TFCertificate", "tf_box", "item_margins", "certify_tf", "certified_margin_tf"]

ASSUMPTIONS = (
    "the sampled loop of the model's transfer function at each point (ZOH, delay, controller)",
    "the coefficients are multilinear in the parameters (MultilinearTF: exact by construction)",
    f"LAPACK eigenvalues and the controller's frequency response exact to {LAPACK_TOL:g}",
    f"corner values exact to {ROUNDING:g} of their absolute-value evaluation",
)

#: Nominal closed-loop spectral radius below which the nominal loop counts as stable.
NOMINAL_RADIUS = 1 - LAPACK_TOL
#: Parameter intervals narrower than this fraction of the box's are not halved further.
MIN_WIDTH = 1e-6
#: Frequency intervals narrower than this fraction of ``pi/h`` are not halved further.
FREQ_WIDTH = 1e-8
#: The tiles of a certificate lie inside the box to this (relative to each bound).
INSIDE_RTOL = 1e-12
#: The tiles' volumes (fractions of the box and of ``[0, pi/h]``) sum to 1 to this.
VOLUME_TOL = 1e-9
#: The nominal plant has a hidden mode at a root ``lam`` (``Re >= 0``) of ``D`` when
#: ``|N(lam)| <=`` this times ``sum|N| max(1, |lam|)^len(N)``.
HIDDEN_MODE_RTOL = 1e-9
#: Items evaluated per batch of the branch and bound.
BATCH = 4096


def tf_box(box: ModelBox, scale: float = 1.0) -> tuple[MultilinearTF, np.ndarray, np.ndarray]:
    """The model and the intervals ``lo``, ``hi`` of its parameters on ``box.scaled(scale)``.

    Parameters of the model that the box fixes (``fixed=``) get degenerate
    intervals.

    Raises
    ------
    CertificateError
        When the model function is not a :class:`MultilinearTF`, or a
        parameter is neither in the box nor fixed.
    """
    tf = box.model_fn
    if not isinstance(tf, MultilinearTF):
        raise CertificateError(f"box {box.name!r}: its model function is a black box "
                               f"({type(tf).__name__}); give a MultilinearTF to certify")
    try:
        scaled = box.scaled(scale) if scale != 1 else box
    except ValueError as exc:
        raise CertificateError(f"box {box.name!r} at scale {scale!r}: {exc}") from None
    lo, hi = [], []
    for name in tf.parameters:
        if name in scaled.names:
            p = scaled[name]
            lo.append(p.lower)
            hi.append(p.upper)
        elif name in box.fixed:
            lo.append(float(box.fixed[name]))
            hi.append(float(box.fixed[name]))
        else:
            raise CertificateError(f"parameter {name} of the model is neither in box "
                                   f"{box.name!r} nor fixed")
    return tf, np.array(lo), np.array(hi)


def _evaluate(coef: np.ndarray, s: np.ndarray):
    """Values and ``s``-derivatives of ``(K, C, n)`` ascending coefficients at ``s`` (K,)."""
    k = np.arange(coef.shape[2])
    pw = s[:, None] ** k[None, :]
    dpw = np.where(k > 0, k * s[:, None] ** np.maximum(k - 1, 0), 0)
    return (coef * pw[:, None, :]).sum(axis=2), (coef * dpw[:, None, :]).sum(axis=2)


def _alias(aN: np.ndarray, aD: np.ndarray, dmin: np.ndarray, w_lo: np.ndarray,
           w_hi: np.ndarray, h: float, terms: int = 8) -> np.ndarray:
    """A bound on ``sum_{k != 0} |P(j w_k)| / |w_k|`` for ``w`` in ``[w_lo, w_hi]`` (module doc).

    ``|w_k| >= 2 pi k/h + w_lo`` (``k > 0``) and ``>= 2 pi |k|/h - w_hi``
    (``k < 0``), all at least ``Omega = 2 pi/h - w_hi >= pi/h``, where
    ``|P(j w)| <= (a/b) |w|^-r``; the first ``terms`` of each side are summed,
    the rest bounded by ``int_K^oo (2 pi x/h - w_hi)^-(r+1) dx``.
    """
    nN, nD = aN.shape[1] - 1, aD.shape[1] - 1
    r = nD - nN
    Om = 2 * math.pi / h - w_hi
    a = (aN * Om[:, None] ** (np.arange(nN + 1) - nN)).sum(axis=1)
    b = dmin - (aD[:, :nD] * Om[:, None] ** (np.arange(nD) - nD)).sum(axis=1)
    k = np.arange(1, terms + 1)[None, :] * (2 * math.pi / h)
    series = ((k + w_lo[:, None]) ** -(r + 1.0) + (k - w_hi[:, None]) ** -(r + 1.0)).sum(axis=1)
    tail = 2 * h / (2 * math.pi * r) * (2 * math.pi * terms / h - w_hi) ** -float(r)
    with np.errstate(divide="ignore"):
        return np.where(b > 0, a / np.where(b > 0, b, 1) * (series + tail) * ROUND_UP, np.inf)


def item_margins(tf: MultilinearTF, qf: ControllerFactor, w_lo, w_hi, lo, hi, angle=None):
    """Exclusion margin of each item (positive: ``G != 0`` proven on it) and its parts.

    Parameters
    ----------
    tf : MultilinearTF
    qf : ControllerFactor
    w_lo, w_hi : ndarray (K,)
        Frequency intervals (rad/s) within ``[0, pi/h]``.
    lo, hi : ndarray (K, n)
        Parameter intervals, in the order of ``tf.parameters``.
    angle : ndarray (K,), optional
        Directions ``u = e^(j angle)`` to test; by default the best of a
        search about the conjugate of ``G_0`` at the box's center.

    Returns
    -------
    dict
        ``margin``, ``hull0`` (the corners' minimum at the center frequency),
        ``penalty``, ``alias``, ``angle``, ``g`` (corner values ``(K, C)``).
    """
    h, m = qf.h, qf.m
    wc, delta = 0.5 * (w_lo + w_hi), 0.5 * (w_hi - w_lo)
    s = 1j * wc
    qc, qd, rq = qf.variation(wc, delta)
    cN, cD = tf.corner_coefficients(lo, hi)
    N, dN = _evaluate(cN, s)
    D, dD = _evaluate(cD, s)
    a0, a1 = (np.full(s.shape, h, complex), h * s) if m == 0 else (np.zeros(s.shape, complex),
                                                                     np.full(s.shape, h, complex))
    g = a1[:, None] * D + qc[:, None] * N
    dg = 1j * (a0[:, None] * D + a1[:, None] * dD + qc[:, None] * dN) + qd[:, None] * N
    aN, aD = np.abs(cN).max(axis=1), np.abs(cD).max(axis=1)
    bD = aD if m == 1 else np.pad(aD, ((0, 0), (1, 0)))
    R = w_hi
    n1 = poly_sup(aN, R, 1)
    nsup = np.abs(N).max(axis=1) + delta * n1
    dsup = np.abs(D).max(axis=1) + delta * poly_sup(aD, R, 1)
    r2 = 0.5 * delta ** 2 * (h * poly_sup(bD, R, 2) + np.abs(qc) * poly_sup(aN, R, 2))
    qsup = np.abs(qc) + delta * np.abs(qd) + rq
    alias = qsup * R * dsup * _alias(aN, aD, np.abs(cD[:, :, -1]).min(axis=1), w_lo, w_hi, h)
    gabs = h * poly_sup(bD, R, 0) + np.abs(qc) * poly_sup(aN, R, 0)
    err = ROUNDING * gabs + LAPACK_TOL * (np.abs(qc) + delta * np.abs(qd)) * nsup
    penalty = r2 + rq * nsup + delta ** 2 * np.abs(qd) * n1 + alias + err
    if angle is None:
        angle = _best_angle(g, dg, delta)
    u = np.exp(1j * np.asarray(angle, float))[:, None]
    hull = (np.real(u * g) - delta[:, None] * np.abs(np.real(u * dg))).min(axis=1)
    return {"margin": hull - penalty, "hull0": np.real(u * g).min(axis=1), "penalty": penalty,
            "alias": alias, "angle": np.asarray(angle, float), "g": g}


def _best_angle(g: np.ndarray, dg: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """The angle of ``u`` maximizing the corners' bound, searched about ``-arg mean(g)``."""
    base = -np.angle(g.mean(axis=1))
    best = base
    for width, n in ((math.pi / 2, 33), (math.pi / 32, 17), (math.pi / 512, 17)):
        cand = best[:, None] + np.linspace(-width, width, n)[None, :]
        u = np.exp(1j * cand)[:, :, None]
        val = (np.real(u * g[:, None, :])
               - delta[:, None, None] * np.abs(np.real(u * dg[:, None, :]))).min(axis=2)
        best = cand[np.arange(len(cand)), np.argmax(val, axis=1)]
    return best


@dataclass(frozen=True, eq=False)
class TFCertificate:
    """Proof that the loop is stable on ``box`` scaled by ``scale`` (module docstring).

    Attributes
    ----------
    controller, box : str
    scale : float
    w_lo, w_hi, lo, hi, angle : ndarray
        The items (frequency interval x parameter box) and their directions;
        they come from halving, so they tile ``[0, pi/h] x box``.
    evaluated : int
        Items evaluated by the branch and bound.
    critical_omega : float
        Center of the item with the least relative clearance (rad/s).
    seconds : float
    assumptions : tuple of str
    """

    controller: str
    box: str
    scale: float
    w_lo: np.ndarray = field(repr=False)
    w_hi: np.ndarray = field(repr=False)
    lo: np.ndarray = field(repr=False)
    hi: np.ndarray = field(repr=False)
    angle: np.ndarray = field(repr=False)
    evaluated: int
    critical_omega: float
    seconds: float
    assumptions: tuple = field(default=ASSUMPTIONS, repr=False)

    @property
    def items(self) -> int:
        """Items of the cover."""
        return len(self.w_lo)

    def check(self, ctrl, box: ModelBox) -> bool:
        """Recompute every item's test with its stored direction, and the tiling's volume."""
        tf, lo, hi = tf_box(box, self.scale)
        qf = ControllerFactor(ctrl, box.delay)
        ok = True
        for sl in range(0, self.items, BATCH):
            part = slice(sl, sl + BATCH)
            res = item_margins(tf, qf, self.w_lo[part], self.w_hi[part], self.lo[part],
                               self.hi[part], self.angle[part])
            ok &= bool(np.all(res["margin"] > 0))
        width = np.where(hi > lo, hi - lo, 1.0)
        vol = ((self.w_hi - self.w_lo) / (math.pi / qf.h)
               * np.prod(np.where(hi > lo, (self.hi - self.lo) / width, 1.0), axis=1)).sum()
        inside = np.all(self.lo >= lo - INSIDE_RTOL * np.abs(lo)) and np.all(self.hi <= hi + INSIDE_RTOL * np.abs(hi))
        return bool(ok and inside and abs(vol - 1) < VOLUME_TOL and _nominal_ok(ctrl, box))

    def summary(self) -> str:
        return (f"certified: stable over {self.box} x{self.scale:.4g} ({self.items} items, "
                f"{self.evaluated} tests, {self.seconds:.2f} s)")


def _nominal_ok(ctrl, box: ModelBox) -> bool:
    """The nominal closed loop's eigenvalues inside :data:`NOMINAL_RADIUS` (every model)."""
    from ..sampled import closed_loop_matrix

    return all(np.abs(np.linalg.eigvals(closed_loop_matrix(Ad, Bd, C, ctrl, 1.0, box.delay))).max()
               < NOMINAL_RADIUS for Ad, Bd, C in box.sampled(np.zeros(box.dim)))


def _loop_conditions(ctrl, box: ModelBox) -> tuple[MultilinearTF, ControllerFactor]:
    """What item 5 of the module docstring asks of the loop at any scale (else
    CertificateError): the sample time, a strictly proper model with no hidden
    unstable mode at the nominal, a stable nominal loop, a controller
    :class:`ControllerFactor` takes.  Returns the model and that factor."""
    if abs(ctrl.dt - box.h) > DT_RTOL * box.h:
        raise CertificateError(f"controller {ctrl.name!r} samples at dt = {ctrl.dt:g} s, box "
                               f"{box.name!r}'s models at h = {box.h:g} s")
    tf, _, _ = tf_box(box)
    if tf.relative_degree < 1:
        raise CertificateError(f"box {box.name!r}: the plant must be strictly proper "
                               f"(relative degree {tf.relative_degree})")
    nom = {**box.fixed, **box.factors(np.zeros(box.dim))}
    N, D = tf.coefficients({n: nom[n] for n in tf.parameters})
    for lam in np.roots(D[::-1]):
        if lam.real >= 0 and abs(np.polyval(N[::-1], lam)) <= HIDDEN_MODE_RTOL * np.abs(N).sum() * max(1, abs(lam)) ** len(N):
            raise CertificateError(f"box {box.name!r}: the nominal plant has a hidden mode at "
                                   f"s = {lam:.4g} (N and D share a root with Re s >= 0)")
    if not _nominal_ok(ctrl, box):
        raise CertificateError(f"controller {ctrl.name!r}: the nominal loop is not stable")
    return tf, ControllerFactor(ctrl, box.delay)


def _order_constant(tf: MultilinearTF, box: ModelBox, lo, hi) -> None:
    """The denominator's leading coefficient of one sign on the box (else CertificateError)."""
    _, cD = tf.corner_coefficients(lo[None], hi[None])
    lead = cD[0, :, -1]
    if not (np.all(lead > 0) or np.all(lead < 0)):
        raise CertificateError(f"box {box.name!r}: the leading coefficient of the denominator "
                               "vanishes or changes sign on the box (the plant's order changes)")


def _split(w_lo, w_hi, lo, hi, res, w_floor: float, p_floor: np.ndarray):
    """Children of failing items, and the items that can no longer be halved.

    An item is halved along the parameter that moves its corners most when the
    corners' hull reaches the origin side or aliasing dominates, else in
    frequency; a frequency interval narrower than ``2 w_floor`` or a parameter
    interval narrower than ``2 p_floor`` (or one that does not move the corners)
    is not halved, so no item reaches the range where rounding decides the test.

    Returns
    -------
    (children, stuck)
        ``children`` as ``(w_lo, w_hi, lo, hi)`` arrays; ``stuck`` a mask of
        the items given that neither direction may halve.
    """
    n = lo.shape[1]
    width = hi - lo
    g = res["g"].reshape((len(lo),) + (2,) * n)
    infl = np.stack([np.abs(np.diff(g, axis=1 + i)).reshape(len(lo), -1).mean(axis=1)
                     for i in range(n)], axis=1) if n else np.zeros((len(lo), 0))
    infl = np.where((width > 2 * p_floor) & (infl > 0), infl, -1.0)
    can_p = infl.max(axis=1, initial=-1.0) > 0
    can_f = (w_hi - w_lo) > 2 * w_floor
    want_p = (res["hull0"] <= 0) | (res["alias"] > 0.5 * np.maximum(res["hull0"], 0))
    p = can_p & (want_p | ~can_f)
    f = can_f & ~p
    out = []
    mid = 0.5 * (w_lo[f] + w_hi[f])
    out.append((np.concatenate([w_lo[f], mid]), np.concatenate([mid, w_hi[f]]),
                np.concatenate([lo[f], lo[f]]), np.concatenate([hi[f], hi[f]])))
    if p.any():
        axis = np.argmax(infl[p], axis=1)
        rows = np.arange(p.sum())
        mid = 0.5 * (lo[p][rows, axis] + hi[p][rows, axis])
        lo2, hi1 = lo[p].copy(), hi[p].copy()
        lo2[rows, axis], hi1[rows, axis] = mid, mid
        out.append((np.concatenate([w_lo[p], w_lo[p]]), np.concatenate([w_hi[p], w_hi[p]]),
                    np.concatenate([lo[p], lo2]), np.concatenate([hi1, hi[p]])))
    return tuple(np.concatenate([o[i] for o in out]) for i in range(4)), ~(p | f)


def certify_tf(ctrl, box: ModelBox, scale: float = 1.0, budget: int = 20_000,
               n0: int = 256) -> TFCertificate:
    """A certificate of stability of ``ctrl`` on ``box.scaled(scale)`` (module docstring).

    Parameters
    ----------
    ctrl : DiscreteController
    box : ModelBox
        Its model function a :class:`MultilinearTF`.
    scale : float
    budget : int
        Items the branch and bound may evaluate.
    n0 : int
        Initial frequency intervals (log-spaced, from ``1e-4 pi/h``, and ``[0, ...]``).

    Raises
    ------
    CertificateError
        What the certificate cannot handle (named), or no cover found within
        ``budget`` (with the frequency and parameters where it failed).
    """
    t0 = time.perf_counter()
    tf, qf = _loop_conditions(ctrl, box)
    _, lo0, hi0 = tf_box(box, scale)
    _order_constant(tf, box, lo0, hi0)
    W = math.pi / qf.h
    edges = np.concatenate([[0.0], np.geomspace(1e-4 * W, W, n0)])
    edges[-1] = W
    pend = (edges[:-1], edges[1:], np.repeat(lo0[None], n0, 0), np.repeat(hi0[None], n0, 0))
    done, evaluated = [], 0
    span = np.where(hi0 > lo0, hi0 - lo0, 1.0)
    while len(pend[0]):
        batch = tuple(a[:BATCH] for a in pend)
        rest = tuple(a[BATCH:] for a in pend)
        res = item_margins(tf, qf, *batch)
        evaluated += len(batch[0])
        ok = res["margin"] > 0
        done.append(tuple(a[ok] for a in batch) + (res["angle"][ok],
                    res["hull0"][ok] / np.maximum(res["penalty"][ok] + res["hull0"][ok], TINY)))
        bad = ~ok
        if bad.any():
            b = tuple(a[bad] for a in batch)
            kids, tiny = _split(*b, {k: v[bad] for k, v in res.items()}, FREQ_WIDTH * W,
                                MIN_WIDTH * span)
            if evaluated > budget or tiny.any():
                j = int(np.argmax(tiny)) if tiny.any() else 0
                where = ", ".join(f"{n}={0.5 * (a + c):.4g}" for n, a, c in
                                  zip(tf.parameters, b[2][j], b[3][j]))
                raise CertificateError(
                    f"not certified over {box.name!r} x{scale:.4g}: "
                    + ("budget of " + str(budget) + " tests spent" if not tiny.any()
                       else "no exclusion at a point") + f" near w = {0.5 * (b[0][j] + b[1][j]):.4g} "
                    f"rad/s, {where}")
            pend = tuple(np.concatenate([r, k]) for r, k in zip(rest, kids))
        else:
            pend = rest
    cols = [np.concatenate([d[i] for d in done]) for i in range(6)]
    crit = float(0.5 * (cols[0] + cols[1])[int(np.argmin(cols[5]))])
    return TFCertificate(ctrl.name, box.name, float(scale), cols[0], cols[1], cols[2], cols[3],
                         cols[4], evaluated, crit, time.perf_counter() - t0)


def certified_margin_tf(ctrl, box: ModelBox, upper: float | None = None, max_scale: float = 4.0,
                        steps: int = 10, rel: float = 0.02, budget: int = 20_000):
    """The largest certified scale ``k`` (bisection) and its certificate, or ``(None, reason)``.

    Starts at ``min(1, 0.99 upper)``; doubles while certified (up to
    ``max_scale``, or halves the gap to ``upper``); stops when the bracket
    is within ``rel`` or after ``steps`` certificates.
    """
    if upper is not None and not upper > 0:
        return None, "the nominal loop is not stable"
    try:
        _loop_conditions(ctrl, box)          # what no smaller scale can mend
    except CertificateError as exc:
        return None, str(exc)
    good, cert, bad, reason = 0.0, None, upper, ""
    k = 1.0 if upper is None else min(1.0, 0.99 * upper)
    for _ in range(steps):
        try:
            c = certify_tf(ctrl, box, k, budget)
            good, cert = k, c
        except CertificateError as exc:
            bad, reason = k, str(exc)
        if bad is not None and good > 0 and bad <= good * (1 + rel):
            break
        if bad is None:
            if good >= max_scale:
                break
            k = min(2 * good, max_scale)
        else:
            k = 0.5 * (good + bad) if good > 0 else 0.5 * bad
    return (good, cert) if cert is not None else (None, reason)
