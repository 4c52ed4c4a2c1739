"""Guaranteed robust stability of the sampled loop over a parameter box: zero exclusion.

The loop is the evaluator's linearized one at one gear segment: the
four-mass chain of eq. (1) at slope ``k1`` (``Plant.linear``), sampled by
the ZOH at ``h``, its motor angle delayed ``d`` samples, and the discrete
controller ``C(z)`` in negative feedback.

The test
--------
1. **Characteristic function.**  With ``Z(s) = M s^2 + C s + K`` the
   chain's tridiagonal impedance matrix, ``D(s) = det Z(s)`` and ``N(s)``
   its (1,1) cofactor, the motor angle is ``P(s) = N / D``.  The ZOH sample
   of ``P`` with the delay is (impulse invariance of ``P(s)/s``; Franklin,
   Powell & Workman, *Digital Control of Dynamic Systems*, eq. 6.37)::

       P_d(e^{jwh}) = (1 - z^-1) z^-d  sum_k P(j w_k) / (j w_k h),   w_k = w + 2 pi k / h,

   and ``1 + C P_d = 0`` on the unit circle is what a pole crossing needs.
   Multiplied by ``h s^(1-m) D(s)`` (``s = jw``; ``m = 1`` when ``C`` has
   no integrator, ``0`` when it has one) it reads ``G = G_0 + E`` with::

       G_0(w, p) = h s^(1-m) D(s, p) + Q(w) N(s, p),
       Q(w) = C(e^{jwh}) (1 - e^{-jwh}) e^{-jwhd} / (jw)^m,
       E(w, p) = s Q(w) D(s, p) sum_{k != 0} P(j w_k) / (j w_k)   (the aliases).

   ``Q`` is smooth on ``[0, pi/h]``: the integrator's pole is taken out by
   partial fractions, ``C = C_r + rho / (z - 1)``.
2. **Mapping theorem.**  ``D`` and ``N`` are multilinear in the fourteen
   physical parameters ``Jm, Ja1..3, fm, fa1..3, k1..3, d1..3`` (each enters
   ``Z`` as a rank-one term), so at fixed ``w`` the value set of ``G_0``
   over a box lies in the convex hull of its 16384 corner values (Zadeh &
   Desoer 1963; Barmish, *New Tools for Robustness of Linear Systems*, 1994,
   sec. 14.4; de Gaston & Safonov, IEEE TAC 33(2), 1988).  ``fa`` scales
   three frictions and is enclosed by three independent ones (a larger box).
3. **A whole frequency interval.**  On ``[w_c - delta, w_c + delta]``,
   ``G_0(w, p) = G_0(w_c, p) + t G_0'(w_c, p) + R_2 + (Q(w) - Q(w_c)) N``
   with ``|t| <= delta``; the first two terms are multilinear in
   ``(p, t)`` (corners at ``t = +-delta``); ``|R_2| <= delta^2/2 max|d2 G_0|``
   by the coefficients of ``D`` and ``N``, which are non-negative and
   increasing in every parameter (matrix-forest theorem), and ``Q``'s change
   is bounded through the controller's resolvent.  The aliases are bounded
   by ``|P(jw)| <= 1 / (Jm w^2 (1 - ||E||))`` for ``|w| >= pi/h``.
4. **Exclusion.**  A direction ``u`` with
   ``min_corners Re(u G_0) - delta |Re(u G_0')| > (every bound above)``
   proves ``G != 0`` over the interval and the box.  Where it fails, the
   interval or the box is halved (branch and bound).
5. **Passivity (a whole frequency interval, the whole box at once).**  The
   torque drives the motor and the motor angle is measured: the loop is
   collocated.  For positive parameters the mobility ``s P(s)`` is positive
   real: with ``x = Z(jw)^{-1} e_1``, ``jw P(jw) = jw x^H (K - w^2 M) x +
   w^2 x^H C x`` (``M``, ``C``, ``K`` real symmetric, ``C`` positive
   semidefinite), so ``Re(jw P(jw)) >= 0`` (Preumont, *Vibration Control
   of Active Structures*, 3rd ed., 2011, sec. 4.7: collocated control).
   Hence every term ``P(j w_k) / (j w_k) = jw_k P(j w_k) / (j w_k)^2`` of
   the sum in 1, aliases included, has a non-positive real part, and so has
   ``S(w) = sum_k P(j w_k) / (j w_k h)``.  The loop's crossing condition is
   ``1 + K(w) S(w) = 0`` with ``K = C(e^{jwh}) (1 - e^{-jwh}) e^{-jwhd} =
   (jw)^m Q``; it needs ``S = -1/K``, whose real part is ``-Re K / |K|^2``.
   So wherever ``Re K < 0`` (the controller's phase lead exceeds the
   sample-and-delay lag) no pole crosses, for every positive parameter
   value: an interval where a bound on ``Re K`` built from ``Q``'s
   variation (step 3) is negative needs no sub-box and no alias bound.
6. **Stability.**  The nominal closed loop is stable (eigenvalues) and no
   parameter of the connected box puts a pole on the unit circle, so none is
   unstable (zero exclusion; Barmish sec. 7.2).  ``D(jw) != 0`` for
   ``w != 0`` (positive dampings), and the controller has no pole on the
   circle but its integrator.

Assumed (and recorded in every certificate): LAPACK's eigenvalues of the
nominal loop and the controller's frequency response are exact to a
relative ``1e-9``; controller poles within ``1e-9`` of ``z = 1`` are
integrators; the floating-point corner values are exact to ``1e-11`` of
their absolute-value evaluation (a few hundred roundings).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._tolerances import TINY
from ._box_loops import physical

__all__ = ["PHYS", "CertificateError", "ControllerFactor", "ChainBox", "SegmentCover",
           "item_margins", "passive_margins", "chain_box", "polynomials", "poly_sup",
           "corner_arrays", "cover_segment"]

#: The fourteen physical parameters of the chain, in the order of every array here.
PHYS = ("Jm", "Ja1", "Ja2", "Ja3", "fm", "fa1", "fa2", "fa3",
        "k1", "k2", "k3", "d1", "d2", "d3")

#: Relative accuracy assumed of LAPACK's results (nominal eigenvalues, ``C(e^jwh)``).
LAPACK_TOL = 1e-9
#: Controller poles this close to ``z = 1`` are integrators.
INTEGRATOR_TOL = 1e-9
#: Relative error bound of the corner values (of their absolute-value evaluation).
ROUNDING = 1e-11
#: Rounding allowance of a proven bound: a bound summed in floating point (a few dozen
#: roundings) is multiplied by this.
ROUND_UP = 1 + 1e-12
#: Below this ``|x|``, ``psi(x) = (1 - e^-x)/x`` is its series ``1 - x/2 + x^2/6`` (error
#: about ``|x|^3/24 < 5e-14``).
PSI_SERIES = 1e-4
#: An item failing its first test is accepted with a re-aimed direction when that
#: margin exceeds this fraction of the item's largest corner value.
ACCEPT_MARGIN = 1e-9
#: sum over odd n >= 3 of 1/n^3 (= 7 zeta(3)/8 - 1 = 0.05179...), rounded up.
_ODD_CUBES = 0.0518


def corner_stats(*args):
    """:func:`._valueset_kernel.corner_stats` (numba, imported on first use)."""
    from ._valueset_kernel import corner_stats as kernel

    return kernel(*args)


def corner_values(*args):
    """:func:`._valueset_kernel.corner_values` (numba, imported on first use)."""
    from ._valueset_kernel import corner_values as kernel

    return kernel(*args)


def warm_up() -> None:
    """Compile (or load from numba's cache) the corner kernel: one item of the reference
    PID's loop over a small M2 box."""
    from ..benchmark import load_benchmark
    from ..controller import reference_pid
    from .uncertainty import UncertaintyBox

    bench = load_benchmark()
    qf = ControllerFactor(reference_pid(bench), bench.control.delay_samples)
    cb = chain_box(bench, UncertaintyBox.from_benchmark(bench, "M2"), 0.1, bench.gear.slopes[0])
    item_margins(qf, [10.0], [11.0], *cb.sub(np.zeros((1, 14)), np.ones((1, 14))))


class CertificateError(ValueError):
    """The loop or the box is outside what the certificate can handle."""


@dataclass(frozen=True)
class ChainBox:
    """Intervals of the fourteen physical parameters (:data:`PHYS`) at one gear slope."""

    lo: np.ndarray
    hi: np.ndarray

    def sub(self, frac_lo: np.ndarray, frac_hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The sub-box at fractions ``[frac_lo, frac_hi]`` of each interval (arrays ``(K, 14)``)."""
        w = self.hi - self.lo
        return self.lo + frac_lo * w, self.lo + frac_hi * w


def chain_box(bench, box, scale: float, slope: float) -> ChainBox:
    """Physical intervals of ``box.scaled(scale)`` at the unscaled gear slope ``slope``.

    Raises
    ------
    CertificateError
        When the scaled box makes a parameter non-positive.
    """
    from .uncertainty import UncertaintyError

    try:
        scaled = box.scaled(scale)
    except UncertaintyError as exc:
        raise CertificateError(f"not certifiable at scale {scale:g}: {exc}") from None
    # the scaled box's lower and upper corners (every factor is monotone in its coordinate)
    ph = physical(bench, scaled.factor_array(np.array([-np.ones(box.dim), np.ones(box.dim)])))
    lo, hi = (np.concatenate([ph["J"][i], ph["f"][i], [slope * ph["k1"][i], ph["k2"][i],
                                                     ph["k3"][i]], ph["d"][i]]) for i in (0, 1))
    if not np.all(lo > 0):
        bad = PHYS[int(np.argmin(lo))]
        raise CertificateError(f"not certifiable at scale {scale:g}: {bad} reaches {lo.min():g}")
    return ChainBox(lo, hi)


# -- the controller's factor Q ----------------------------------------------------------

class ControllerFactor:
    """``Q(w)`` of the module docstring, with its variation over a frequency interval.

    Parameters
    ----------
    ctrl : DiscreteController
    delay : int
        Measurement delay ``d`` in samples.

    Raises
    ------
    CertificateError
        A controller with more than one pole at ``z = 1`` or a pole elsewhere
        on the unit circle.
    """

    def __init__(self, ctrl, delay: int):
        from scipy.linalg import matrix_balance, schur, solve_sylvester

        self.h, self.d = float(ctrl.dt), int(delay)
        A, B, C = np.asarray(ctrl.A, float), np.asarray(ctrl.B, float), np.asarray(ctrl.C, float)
        self.D = float(np.asarray(ctrl.D).ravel()[0])
        ev = np.linalg.eigvals(A) if A.size else np.zeros(0)
        at_one = np.abs(ev - 1) < INTEGRATOR_TOL
        on_circle = (np.abs(np.abs(ev) - 1) < INTEGRATOR_TOL) & ~at_one
        if at_one.sum() > 1 or on_circle.any():
            raise CertificateError(
                f"controller {ctrl.name!r}: not certifiable: {int(at_one.sum())} pole(s) at z = 1 "
                f"and {int(on_circle.sum())} elsewhere on the unit circle (at most one "
                "integrator, no other pole on the circle)")
        self.integrator = bool(at_one.any())
        self.m = 0 if self.integrator else 1
        self.rho = 0.0
        if A.size:
            A, (sc, _) = matrix_balance(A, permute=False, separate=True)
            B, C = B / sc[:, None], C * sc[None, :]
        if self.integrator:
            T, Z, sdim = schur(A, output="real", sort=lambda re, im: abs(complex(re, im) - 1)
                               < 1e3 * INTEGRATOR_TOL)
            if sdim != 1 or abs(T[0, 0] - 1) >= INTEGRATOR_TOL:
                raise CertificateError(f"controller {ctrl.name!r}: not certifiable: its "
                                       f"integrator is ill-conditioned (Schur value "
                                       f"{T[0, 0]:.12g})")
            Bt, Ct = Z.T @ B, C @ Z
            t12, T22 = T[:1, 1:], T[1:, 1:]
            # [[1, X], [0, I]] decouples the integrator: X T22 - T11 X = t12
            X = (solve_sylvester(-T[:1, :1], T22, t12) if T22.size
                 else np.zeros((1, 0)))
            b1 = Bt[:1] - X @ Bt[1:]
            c2 = Ct[:, :1] @ X + Ct[:, 1:]
            self.rho = float(Ct[0, 0] * b1[0, 0])
            A, B, C = T22, Bt[1:], c2
        if A.size:
            A, (sc, perm) = matrix_balance(A, permute=False, separate=True)
            B, C = B / sc[:, None], C * sc[None, :]
        self.A, self.B, self.C = A, B, C
        # partial fractions of C_r (when its eigenvectors are well conditioned)
        self.poles = self.residues = None
        if A.size:
            ev, V = np.linalg.eig(A)
            if np.linalg.cond(V) < 1e8:
                self.poles = ev
                self.residues = (C @ V)[0] * np.linalg.solve(V, B)[:, 0]

    def _resolvents(self, z: np.ndarray) -> np.ndarray:
        n = self.A.shape[0]
        return np.linalg.inv(z[:, None, None] * np.eye(n) - self.A)

    def _phi(self, omega: np.ndarray):
        """``phi_1`` (multiplying ``C_r``) and ``phi_2`` (multiplying ``rho``)."""
        h, d = self.h, self.d
        zi = np.exp(-1j * omega * h)
        if self.integrator:
            return (1 - zi) * zi ** d, zi ** (d + 1)
        x = 1j * omega * h
        psi = np.where(np.abs(x) < PSI_SERIES, 1 - x / 2 + x * x / 6, -np.expm1(-x) / np.where(x == 0, 1, x))
        return h * psi * zi ** d, np.zeros_like(zi)

    def values(self, omega) -> np.ndarray:
        """``Q(w)`` at the frequencies ``omega`` (rad/s)."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        z = np.exp(1j * omega * self.h)
        cr = np.full(z.shape, self.D, dtype=complex)
        if self.A.size:
            R = self._resolvents(z)
            cr = cr + (self.C[None] @ R @ self.B[None])[:, 0, 0]
        phi1, phi2 = self._phi(omega)
        return cr * phi1 + self.rho * phi2

    def variation(self, center, delta):
        """``Q(w_c)``, ``dQ/dw(w_c)`` and a bound on ``|Q(w) - Q(w_c) - (w - w_c) Q'(w_c)|``.

        For ``|w - w_c| <= delta``.  The resolvent identity, twice, gives
        ``C_r(z) - C_r(z_c) - (z - z_c) C_r'(z_c) = (z - z_c)^2 c R_c^2 R(z) b``,
        ``||R(z) b|| <= ||R_c b|| / (1 - eps ||R_c||)`` with ``eps = delta h
        >= |z - z_c|``; with well-conditioned eigenvectors, the partial
        fractions ``r_i / (z - p_i)`` bound it term by term,
        ``eps^2 sum |r_i| / (|z_c - p_i|^2 (|z_c - p_i| - eps))`` (the smaller
        is used); ``z(w)``'s own curvature adds ``|C_r'| (delta h)^2 / 2``;
        the factors ``phi`` have explicit derivative bounds.  Infinite where
        neither applies.
        """
        center = np.atleast_1d(np.asarray(center, dtype=float))
        delta = np.atleast_1d(np.asarray(delta, dtype=float))
        h, d = self.h, self.d
        z = np.exp(1j * center * h)
        eps = delta * h
        cr = np.full(z.shape, self.D, dtype=complex)
        cw = np.zeros(z.shape, dtype=complex)          # dC_r/dw
        rc = np.zeros(z.shape)
        if self.A.size:
            R = self._resolvents(z)
            cR, Rb = self.C[None] @ R, R @ self.B[None]
            cr = cr + (cR @ self.B[None])[:, 0, 0]
            cRR = cR @ R
            dz = -(cRR @ self.B[None])[:, 0, 0]
            cw = 1j * h * z * dz
            nR = np.linalg.norm(R, ord=2, axis=(1, 2))
            ok = eps * nR < 0.5
            rc = np.where(ok, eps ** 2 * np.linalg.norm(cRR[:, 0, :], axis=1)
                          * np.linalg.norm(Rb[:, :, 0], axis=1) / np.where(ok, 1 - eps * nR, 1),
                          np.inf)
            if self.poles is not None:
                # C_r = D + sum r_i / (z - p_i): the remainder of each term, exactly bounded
                dist = np.abs(z[:, None] - self.poles[None, :])
                near = eps[:, None] < dist
                terms = np.abs(self.residues)[None, :] / (dist ** 2 * np.where(near, dist - eps[:, None], 1))
                pf = np.where(near.all(axis=1), eps ** 2 * terms.sum(axis=1) * (1 + LAPACK_TOL), np.inf)
                rc = np.minimum(rc, pf)
            rc = rc + np.abs(dz) * eps ** 2 / 2
        zi = np.exp(-1j * center * h)
        phi1, phi2 = self._phi(center)
        if self.integrator:
            dphi1 = (-1j * h * d) * phi1 + 1j * h * zi ** (d + 1)
            dphi2 = (-1j * h * (d + 1)) * phi2
            f1, f2 = h * (2 * d + 1), h * h * (d * d + (d + 1) ** 2)
            g2 = h * h * (d + 1) ** 2
        else:
            x = 1j * center * h
            small = np.abs(x) < PSI_SERIES
            xs = np.where(small, 1, x)
            # phi1 = h e^{-xd} psi(x), psi = (1 - e^-x)/x, psi' = (e^-x (1 + x) - 1)/x^2
            psi = np.where(small, 1 - x / 2 + x * x / 6, -np.expm1(-x) / xs)
            dpsi = np.where(small, -0.5 + x / 3, (np.exp(-x) * (1 + x) - 1) / xs ** 2)
            dphi1 = h * zi ** d * (1j * h) * (dpsi - d * psi)
            dphi2 = np.zeros_like(zi)
            f1, f2, g2 = h * h * (d + 1), h ** 3 * (d + 1) ** 2, 0.0
        q = cr * phi1 + self.rho * phi2
        qd = cw * phi1 + cr * dphi1 + self.rho * dphi2
        rq = (delta ** 2 * np.abs(cw) * f1 + np.abs(cr) * delta ** 2 * f2 / 2
              + delta ** 3 * np.abs(cw) * f2 / 2 + rc * (np.abs(phi1) + delta * f1)
              + abs(self.rho) * delta ** 2 * g2 / 2)
        return q, qd, rq + LAPACK_TOL * (np.abs(q) + delta * np.abs(qd))


# -- polynomial bounds ---------------------------------------------------------------------

def _pmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise product of ascending coefficient arrays ``(K, n)`` and ``(K, m)``."""
    out = np.zeros((a.shape[0], a.shape[1] + b.shape[1] - 1))
    for j in range(b.shape[1]):
        out[:, j:j + a.shape[1]] += a * b[:, j:j + 1]
    return out


def _padd(*ps: np.ndarray) -> np.ndarray:
    n = max(p.shape[1] for p in ps)
    return sum(np.pad(p, ((0, 0), (0, n - p.shape[1]))) for p in ps)


def polynomials(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients (ascending in ``s``) of ``D`` and ``N`` at the parameters ``hi`` (rows ``(K, 14)``).

    Every coefficient is a polynomial with non-negative coefficients in the
    physical parameters (matrix-forest theorem), so these bound the
    coefficients over the box ``[lo, hi]``; ``lo`` is unused but for the shape.
    """
    hi = np.atleast_2d(hi)
    zero = np.zeros(len(hi))
    c = [np.stack([zero, hi[:, 4 + i], hi[:, i]], axis=1) for i in range(4)]
    z = [np.stack([hi[:, 8 + i], hi[:, 11 + i]], axis=1) for i in range(3)]
    e4 = _padd(c[3], z[2])
    e3 = _padd(_pmul(_padd(c[2], z[1], z[2]), e4), -_pmul(z[2], z[2]))
    e2 = _padd(_pmul(_padd(c[1], z[0], z[1]), e3), -_pmul(_pmul(z[1], z[1]), e4))
    D = _padd(_pmul(_padd(c[0], z[0]), e2), -_pmul(_pmul(z[0], z[0]), e3))
    return np.abs(D), np.abs(e2)


def poly_sup(coef: np.ndarray, R: np.ndarray, order: int) -> np.ndarray:
    """``sum_k c_k k!/(k-order)! R^(k-order)``: a bound on ``|p^(order)(s)|`` for ``|s| <= R``."""
    k = np.arange(coef.shape[1], dtype=float)
    fall = np.ones_like(k)
    for j in range(order):
        fall = fall * np.maximum(k - j, 0)
    powers = np.where(k >= order, R[:, None] ** np.maximum(k - order, 0), 0.0)
    return (coef * fall * powers).sum(axis=1) * ROUND_UP


def _alias_bound(lo: np.ndarray, hi: np.ndarray, w_max: np.ndarray, h: float) -> np.ndarray:
    """A bound on ``sum_{k != 0} |P(j w_k)| / |w_k|`` for ``0 <= w <= w_max <= pi/h`` (module doc)."""
    J = lo[:, :4]
    K = np.stack([hi[:, 8], hi[:, 9], hi[:, 10]], axis=1)
    Dm = np.stack([hi[:, 11], hi[:, 12], hi[:, 13]], axis=1)

    def row_sums(e, diag):
        a, b, c = e[:, 0], e[:, 1], e[:, 2]
        mat = np.zeros((len(e), 4, 4))
        mat[:, 0, 0], mat[:, 1, 1], mat[:, 2, 2], mat[:, 3, 3] = a, a + b, b + c, c
        mat[:, 0, 1] = mat[:, 1, 0] = a
        mat[:, 1, 2] = mat[:, 2, 1] = b
        mat[:, 2, 3] = mat[:, 3, 2] = c
        mat = mat + diag[:, :, None] * np.eye(4)
        scale = 1 / np.sqrt(J)
        return (mat * scale[:, :, None] * scale[:, None, :]).sum(axis=2).max(axis=1)

    kK = row_sums(K, np.zeros((len(lo), 4)))
    kC = row_sums(Dm, hi[:, 4:8])
    Om = 2 * math.pi / h - w_max
    eps = (kK + Om * kC) / Om ** 2
    if np.any(eps >= 0.5):
        return np.full(len(lo), np.inf)
    s = 1 / Om ** 3 + (h / (2 * math.pi)) ** 3 + 2 * (h / math.pi) ** 3 * _ODD_CUBES
    return s / (J[:, 0] * (1 - eps))


# -- passivity: a frequency interval over every positive parameter ----------------------------

def passive_margins(qf: ControllerFactor, w_lo, w_hi) -> np.ndarray:
    """``-max Re K(w)`` over each interval, relative to a bound on ``|K|`` (step 5).

    Positive: no closed-loop pole crosses the unit circle at a frequency of the
    interval, for any positive parameters of the chain.  An interval that
    starts at ``w = 0`` is never passed.  With ``w = w_c + t``,
    ``|t| <= delta`` and ``Q = Q_c + t Q'_c + r``, ``|r| <= r_Q``
    (:meth:`ControllerFactor.variation`): ``K = Q`` when ``m = 0``, and when
    ``m = 1``, ``K = j w_c Q_c + t j (Q_c + w_c Q'_c) + t^2 j Q'_c + j w r``.

    Parameters
    ----------
    qf : ControllerFactor
    w_lo, w_hi : array_like (K,)
        Frequency intervals (rad/s), within ``[0, pi/h]``.

    Returns
    -------
    ndarray (K,)
    """
    w_lo, w_hi = np.atleast_1d(np.asarray(w_lo, float)), np.atleast_1d(np.asarray(w_hi, float))
    wc, delta = 0.5 * (w_lo + w_hi), 0.5 * (w_hi - w_lo)
    q, qd, rq = qf.variation(wc, delta)
    if qf.m == 0:
        top = q.real + delta * np.abs(qd.real) + rq
        size = np.abs(q) + delta * np.abs(qd) + rq
    else:
        k0, k1, k2 = 1j * wc * q, 1j * (q + wc * qd), 1j * qd
        top = k0.real + delta * np.abs(k1.real) + delta ** 2 * np.maximum(k2.real, 0) + w_hi * rq
        size = np.abs(k0) + delta * np.abs(k1) + delta ** 2 * np.abs(k2) + w_hi * rq
    # a handful of roundings, each within 2^-53 of ``size``
    top = top + ROUNDING * size
    out = np.full(top.shape, -np.inf)
    ok = np.isfinite(top) & (w_lo > 0)            # w = 0 is the integrators' (step 1)
    out[ok] = -top[ok] / np.maximum(size[ok], TINY)
    return out


# -- one item: a frequency interval and a sub-box ---------------------------------------------

def _impedances(s: np.ndarray, lo: np.ndarray, hi: np.ndarray):
    """Kernel inputs: the four values of each ``c_i``, ``z_i`` and their ``s``-derivatives."""
    K = len(s)
    cv = np.empty((K, 4, 4), complex)
    cd = np.empty((K, 4, 4), complex)
    zv = np.empty((K, 3, 4), complex)
    zd = np.empty((K, 3, 4), complex)
    ss = s[:, None]
    for i in range(4):
        J = np.stack([lo[:, i], lo[:, i], hi[:, i], hi[:, i]], axis=1)
        f = np.stack([lo[:, 4 + i], hi[:, 4 + i], lo[:, 4 + i], hi[:, 4 + i]], axis=1)
        cv[:, i] = J * ss * ss + f * ss
        cd[:, i] = 2 * J * ss + f
    for i in range(3):
        k = np.stack([lo[:, 8 + i], lo[:, 8 + i], hi[:, 8 + i], hi[:, 8 + i]], axis=1)
        d = np.stack([lo[:, 11 + i], hi[:, 11 + i], lo[:, 11 + i], hi[:, 11 + i]], axis=1)
        zv[:, i] = k + d * ss
        zd[:, i] = d + 0 * ss
    return cv, cd, zv, zd


def _compact(cv, cd, zv, zd, lo, hi):
    """The distinct values of each impedance first, and how many there are ``(K, 7)``.

    A degenerate interval (a parameter not in the box) makes two of the four
    corner values equal; visiting each value once gives the same statistics.
    """
    flat = hi <= lo
    n = np.empty((len(lo), 7), dtype=np.int64)
    cv, cd, zv, zd = cv.copy(), cd.copy(), zv.copy(), zd.copy()
    pairs = [(i, 4 + i) for i in range(4)] + [(8 + i, 11 + i) for i in range(3)]
    for j, (a, b) in enumerate(pairs):
        va, vb = (cv, cd) if j < 4 else (zv, zd)
        i = j if j < 4 else j - 4
        fa, fb = flat[:, a], flat[:, b]
        n[:, j] = np.where(fa & fb, 1, np.where(fa | fb, 2, 4))
        only_b = fb & ~fa                 # distinct values at 0 and 2
        for arr in (va, vb):
            arr[only_b, i, 1] = arr[only_b, i, 2]
    return cv, cd, zv, zd, n


def _normalization(s: np.ndarray, h: float, m: int):
    """``a0, a1`` of ``G = a1 D + Q N``, ``dG/ds = a0 D + a1 D' + Q N'``."""
    if m == 0:
        return np.full(s.shape, h, dtype=complex), h * s
    return np.zeros(s.shape, dtype=complex), np.full(s.shape, h, dtype=complex)


def _stats(*arrays) -> np.ndarray:
    """:func:`corner_stats` of the items, on two threads when there are many (the kernel drops the GIL)."""
    K = len(arrays[0])
    if K < 16:
        return corner_stats(*arrays)
    from concurrent.futures import ThreadPoolExecutor

    half = K // 2
    with ThreadPoolExecutor(2) as pool:
        parts = list(pool.map(lambda sl: corner_stats(*(a[sl] for a in arrays)),
                              (slice(0, half), slice(half, K))))
    return np.concatenate(parts)


def item_margins(qf: ControllerFactor, w_lo, w_hi, lo, hi, u=None):
    """Exclusion margin of each item (positive: ``G != 0`` proven there) and its parts.

    Parameters
    ----------
    qf : ControllerFactor
    w_lo, w_hi : array_like (K,)
        Frequency intervals (rad/s), within ``[0, pi/h]``.
    lo, hi : ndarray (K, 14)
        Physical parameter boxes (:data:`PHYS`).
    u : array_like (K,) of complex, optional
        Unit directions; default: that of ``G_0`` at the box's center.

    Returns
    -------
    dict
        ``margin`` (K,), ``hull`` (the corner minimum with the interval's
        first-order term), ``hull0`` (without it), ``penalty`` (the bounds
        subtracted), ``freq_penalty`` (the part that shrinks with the
        interval), ``u``, ``lam`` (the rotation rate taken out of the
        interval's first-order term) and ``parts`` (the bounds one by one).
    """
    w_lo, w_hi = np.asarray(w_lo, float), np.asarray(w_hi, float)
    lo, hi = np.atleast_2d(lo), np.atleast_2d(hi)
    wc, delta = 0.5 * (w_lo + w_hi), 0.5 * (w_hi - w_lo)
    s = 1j * wc
    h, m = qf.h, qf.m
    qc, qd, rq = qf.variation(wc, delta)
    a0, a1 = _normalization(s, h, m)
    mid = 0.5 * (lo + hi)
    cv, cd, zv, zd = _impedances(s, mid, mid)
    g0, dg0 = _center_values(cv, cd, zv, zd, a0, a1, qc, qd)
    lam = dg0 / np.where(g0 == 0, 1, g0)
    if u is None:
        u = np.conj(g0) / np.maximum(np.abs(g0), TINY)
    u = np.asarray(u, dtype=complex)
    cv, cd, zv, zd, n = _compact(*_impedances(s, lo, hi), lo, hi)
    st = _stats(cv, cd, zv, zd, a0, a1, qc, qd, lam, u, delta, n)
    best, best0, nmax, dmax, gmax, dgmax = st.T
    aD, aN = polynomials(lo, hi)
    R = w_hi
    bD = aD if m == 1 else np.pad(aD, ((0, 0), (1, 0)))[:, :aD.shape[1] + 1]
    r2 = 0.5 * delta ** 2 * (h * poly_sup(bD, R, 2) + np.abs(qc) * poly_sup(aN, R, 2))
    n1 = poly_sup(aN, R, 1)
    nsup = nmax + delta * n1
    dsup = dmax + delta * poly_sup(aD, R, 1)
    qsup = np.abs(qc) + delta * np.abs(qd) + rq
    esup = qsup * R * dsup * _alias_bound(lo, hi, w_hi, h)
    gabs = h * poly_sup(bD, R, 0) + np.abs(qc) * poly_sup(aN, R, 0)
    err = (ROUNDING * gabs * (1 + 9 * delta / np.maximum(R, TINY))
           + LAPACK_TOL * (np.abs(qc) + delta * np.abs(qd)) * nsup)
    qn = rq * nsup + delta ** 2 * np.abs(qd) * n1
    # H = e^{-lam t} G_0: its first-order model is in the corners' test; the rest
    ld = np.abs(lam) * delta
    grow = np.exp(ld)
    rot = (np.abs(lam) * delta ** 2 * dgmax + 0.5 * ld ** 2 * grow * (gmax + delta * dgmax))
    rest = grow * (qn + r2 + esup + err)
    freq = rot + grow * (qn + r2) + (best0 - best)
    penalty = rot + rest
    return {"margin": best - penalty, "hull": best, "hull0": best0, "penalty": penalty,
            "freq_penalty": freq, "u": u, "lam": lam, "parts": {"controller": qn, "r2": r2, "alias": esup,
                                                    "round": err}}


def _center_values(cv, cd, zv, zd, a0, a1, qc, qd):
    """``G_0`` and ``dG_0/dw`` at degenerate boxes (all four values equal: the first)."""
    c = [cv[:, i, 0] for i in range(4)]
    cp = [cd[:, i, 0] for i in range(4)]
    z = [zv[:, i, 0] for i in range(3)]
    zp = [zd[:, i, 0] for i in range(3)]
    e4, e4d = c[3] + z[2], cp[3] + zp[2]
    a3, a3d = c[2] + z[1] + z[2], cp[2] + zp[1] + zp[2]
    e3, e3d = a3 * e4 - z[2] ** 2, a3d * e4 + a3 * e4d - 2 * z[2] * zp[2]
    a2, a2d = c[1] + z[0] + z[1], cp[1] + zp[0] + zp[1]
    e2 = a2 * e3 - z[1] ** 2 * e4
    e2d = a2d * e3 + a2 * e3d - 2 * z[1] * zp[1] * e4 - z[1] ** 2 * e4d
    a1c, a1d = c[0] + z[0], cp[0] + zp[0]
    D = a1c * e2 - z[0] ** 2 * e3
    Dd = a1d * e2 + a1c * e2d - 2 * z[0] * zp[0] * e3 - z[0] ** 2 * e3d
    return a1 * D + qc * e2, 1j * (a0 * D + a1 * Dd + qc * e2d) + qd * e2


def corner_arrays(qf: ControllerFactor, w_lo: float, w_hi: float, lo, hi):
    """``G_0(w_c)`` and ``dG_0/dw`` at the 16384 corners of one item (direction search, tests)."""
    wc = 0.5 * (w_lo + w_hi)
    s = np.array([1j * wc])
    qc, qd, _ = qf.variation(np.array([wc]), np.array([0.0]))
    a0, a1 = _normalization(s, qf.h, qf.m)
    cv, cd, zv, zd = _impedances(s, np.atleast_2d(lo), np.atleast_2d(hi))
    return corner_values(cv[0], cd[0], zv[0], zd[0], a0[0], a1[0], qc[0], qd[0])


# -- branch and bound over frequency intervals and sub-boxes -------------------------------

#: Relative distance of a box's hull from the origin below which the box is halved.
CLEARANCE = 5e-3

#: Parameters tried (besides a frequency split) when an item is halved.
AXES_TRIED = 2

#: Axis of the corner array (reshaped to 14 binary axes) -> index in :data:`PHYS`.
_CORNER_AXES = (10, 13, 3, 7, 9, 12, 2, 6, 8, 11, 1, 5, 0, 4)


@dataclass(eq=False)
class SegmentCover:
    """Items that together cover ``[0, w_max] x box`` at one gear segment.

    Each item ``i`` is the frequency interval ``[w_lo[i], w_hi[i]]`` times the
    sub-box at fractions ``[frac_lo[i], frac_hi[i]]`` of the box's intervals,
    with the direction ``angle[i]`` of its exclusion test, or, where
    ``passive[i]``, proven by passivity (:func:`passive_margins`; its angle
    is unused).
    """

    w_lo: np.ndarray
    w_hi: np.ndarray
    frac_lo: np.ndarray
    frac_hi: np.ndarray
    angle: np.ndarray
    passive: np.ndarray | None = None

    def __post_init__(self):
        if self.passive is None:
            self.passive = np.zeros(len(self.w_lo), dtype=bool)
        self.passive = np.asarray(self.passive, dtype=bool)

    def __len__(self) -> int:
        return len(self.w_lo)

    def __eq__(self, other) -> bool:
        return isinstance(other, SegmentCover) and all(
            np.array_equal(getattr(self, k), getattr(other, k))
            for k in ("w_lo", "w_hi", "frac_lo", "frac_hi", "angle", "passive"))


def _hull_candidates(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Indices of the points ``(x, y)`` not strictly inside the quadrilateral of their
    extreme points (leftmost, lowest, rightmost, highest).

    That quadrilateral lies inside the hull, so a point strictly inside it is no
    hull vertex (Akl & Toussaint, Inf. Proc. Letters 7(5), 1978): the hull of the
    points kept is the hull of all.  The indices are in increasing order.
    """
    if x.size < 64:
        return np.arange(x.size)
    corner = [int(np.argmin(x)), int(np.argmin(y)), int(np.argmax(x)), int(np.argmax(y))]
    ax, ay = x[corner], y[corner]                       # counter-clockwise
    ex, ey = np.roll(ax, -1) - ax, np.roll(ay, -1) - ay
    edges = [k for k in range(4) if ex[k] != 0 or ey[k] != 0]
    if len(edges) < 3:                                  # degenerate: keep every point
        return np.arange(x.size)
    inside = np.ones(x.size, dtype=bool)
    for k in edges:
        inside &= ex[k] * (y - ay[k]) > ey[k] * (x - ax[k])
    return np.flatnonzero(~inside)


def _closest_direction(points: np.ndarray) -> complex | None:
    """``conj(x)/|x|`` of the point ``x`` of ``hull(points)`` closest to 0; None if 0 is inside.

    ``max_{|u|=1} min_i Re(u p_i)`` is the distance from the origin to the
    convex hull (support functions), attained at that direction.
    """
    from scipy.spatial import ConvexHull, QhullError

    x, y = points.real, points.imag
    keep = _hull_candidates(x, y)
    xy = np.column_stack([x[keep], y[keep]])
    try:
        ring = xy[ConvexHull(xy).vertices]            # counter-clockwise
    except (QhullError, ValueError):
        return None
    a, b = ring, np.roll(ring, -1, axis=0)
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    if np.all(cross > 0):                             # the origin is inside
        return None
    e = b - a
    t = np.clip(-(a * e).sum(axis=1) / np.maximum((e * e).sum(axis=1), TINY), 0, 1)
    near = a + t[:, None] * e
    x = near[int(np.argmin(np.hypot(near[:, 0], near[:, 1])))]
    x = complex(x[0], x[1])
    return np.conj(x) / abs(x) if x != 0 else None


def _best_direction(g: np.ndarray, dg: np.ndarray, delta: float, u0: complex,
                    lam: complex = 0j) -> complex:
    """The unit ``u`` maximizing ``min Re(u g) - delta |Re(u (dg - lam g))|``.

    That minimum is the support function of the points ``g +- delta (dg - lam g)``,
    so the best ``u`` points to their hull's closest point; ``u0`` when the
    hull holds the origin.
    """
    pts = g if delta == 0 else np.concatenate([g + delta * (dg - lam * g),
                                               g - delta * (dg - lam * g)])
    u = _closest_direction(pts)
    return u0 if u is None else u


def _split_axes(g: np.ndarray, n: int = 3) -> list[int]:
    """The ``n`` physical parameters whose corners differ most (mean |difference| of ``G_0``)."""
    G = g.reshape((2,) * 14)
    infl = np.array([np.abs(np.diff(G, axis=a)).mean() for a in range(14)])
    return [_CORNER_AXES[int(a)] for a in np.argsort(-infl, kind="stable")[:n]]


def _halves(w, flo, fhi, axis):
    """The two children of an item: halves in frequency (``axis < 0``) or of parameter ``axis``."""
    if axis < 0:
        mid = 0.5 * (w[0] + w[1])
        return [((w[0], mid), flo, fhi), ((mid, w[1]), flo, fhi)]
    mid = 0.5 * (flo[axis] + fhi[axis])
    h1, l2 = fhi.copy(), flo.copy()
    h1[axis], l2[axis] = mid, mid
    return [(tuple(w), flo, h1), (tuple(w), l2, fhi)]


def cover_segment(qf: ControllerFactor, cb: ChainBox, w_max: float, n0: int = 512,
                  budget: int = 6000) -> tuple[SegmentCover | None, dict]:
    """Branch and bound: items covering ``[0, w_max] x cb`` that all pass, or ``None``.

    Starts from ``n0`` log-spaced frequency intervals and the whole box.  An
    interval that passes the passivity test (:func:`passive_margins`) is
    proven over the whole box at once.  A failing item gets the best
    direction of its test (the hull's closest point to the origin); if it
    still fails, its box is halved along the
    parameter (of the :data:`AXES_TRIED` whose corners differ most) whose
    halves' hulls stay farthest from the origin, while the hull at the
    interval's center is within :data:`CLEARANCE` of its size from the
    origin and neither frequency half passes the passivity test; otherwise
    its frequency interval is halved.

    Returns
    -------
    (SegmentCover or None, info)
        ``info``: ``items`` evaluated, the frequency ``critical_omega`` and
        value ``relative_margin`` of the smallest margin relative to the
        hull's distance and, on failure, ``reason``.
    """
    edges = np.concatenate([[0.0], np.geomspace(0.05, w_max, n0)])
    queue = [((a, b), np.zeros(14), np.ones(14), None) for a, b in zip(edges[:-1], edges[1:])]
    done = {k: [] for k in ("w_lo", "w_hi", "frac_lo", "frac_hi", "angle", "passive")}
    tried, worst = 0, (math.inf, math.nan)

    def evaluate(items, dirs):
        w = np.array([it[0] for it in items])
        lo, hi = cb.sub(np.array([it[1] for it in items]), np.array([it[2] for it in items]))
        return w, lo, hi, item_margins(qf, w[:, 0], w[:, 1], lo, hi, dirs)

    def accept(item, u, margin, scale, passive=False):
        nonlocal worst
        (a, b), flo, fhi = item[:3]
        if not passive and margin / scale < worst[0]:
            worst = (margin / scale, 0.5 * (a + b))
        for k, v in zip(done, (a, b, flo, fhi, 0.0 if passive else float(np.angle(u)), passive)):
            done[k].append(v)

    def passive(items):
        w = np.array([it[0] for it in items]).reshape(-1, 2)
        return passive_margins(qf, w[:, 0], w[:, 1]) > 0

    def enqueue(items, proven, u):
        """Accept the fresh frequency intervals proven passive, queue the others."""
        for item, ok in zip(items, proven):
            if ok:
                accept(item, None, 0.0, 1.0, passive=True)
            else:
                queue.append((*item[:3], u))

    fresh, queue = queue, []
    enqueue(fresh, passive(fresh), None)
    while queue:
        if tried + len(queue) > budget:
            return None, {"items": tried, "reason": f"budget of {budget} items spent",
                          "critical_omega": worst[1]}
        dirs = [it[3] for it in queue]
        w, lo, hi, res = evaluate(queue, None if any(d is None for d in dirs) else np.array(dirs))
        tried += len(queue)
        open_, children = [], []
        for i, item in enumerate(queue):
            if res["margin"][i] > 0:
                accept(item, res["u"][i], res["margin"][i], max(abs(res["hull0"][i]), TINY))
                continue
            # the best direction, and the margin it gives (the penalty does not depend on it)
            g, dg = corner_arrays(qf, w[i, 0], w[i, 1], lo[i], hi[i])
            delta, lam = 0.5 * (w[i, 1] - w[i, 0]), res["lam"][i]
            u = _best_direction(g, dg, delta, res["u"][i], lam)
            hull = float(np.min((u * g).real - delta * np.abs((u * (dg - lam * g)).real)))
            if hull - res["penalty"][i] > ACCEPT_MARGIN * np.abs(g).max():
                accept(item, u, hull - res["penalty"][i], max(abs(res["hull0"][i]), TINY))
                continue
            u0 = _best_direction(g, dg, 0.0, u)
            d0 = float((u0 * g).real.min())
            fpen = res["freq_penalty"][i] - (res["hull0"][i] - res["hull"][i]) + (
                float((u * g).real.min()) - hull)
            open_.append((item, u, d0 / np.abs(g).max(), fpen))
            for ax in _split_axes(g, AXES_TRIED):
                children += [(*c, u0) for c in _halves(item[0], item[1], item[2], ax)]
        queue = []
        if not open_:
            break
        # halve the frequency interval (its penalty at least halves) or the box along
        # the parameter whose halves' hulls gain the most distance from the origin
        _, _, _, cres = evaluate(children, np.array([c[3] for c in children]))
        _, _, _, own = evaluate(children, None)
        tried += 2 * len(children)
        d = np.maximum(cres["hull0"], own["hull0"])
        k = 2 * AXES_TRIED
        halves = [_halves(*item[:3], -1) for item, *_ in open_]
        halves_pass = passive([c for pair in halves for c in pair])
        for j, (item, u, d0, fpen) in enumerate(open_):
            worst_half = np.minimum(d[k * j:k * (j + 1):2], d[k * j + 1:k * (j + 1):2])
            best = int(np.argmax(worst_half))
            # the box is halved while its hull at the interval's center comes closer to
            # the origin than CLEARANCE of its size; then the interval is
            if np.isfinite(fpen) and d0 < CLEARANCE and not halves_pass[2 * j:2 * j + 2].any():
                pick = k * j + 2 * best
                queue += [(*c[:3], u) for c in children[pick:pick + 2]]
            else:
                enqueue(halves[j], halves_pass[2 * j:2 * j + 2], u)
    order = np.lexsort((np.array(done["w_lo"]),))
    cover = SegmentCover(*(np.asarray(done[k])[order] for k in
                           ("w_lo", "w_hi", "frac_lo", "frac_hi", "angle", "passive")))
    return cover, {"items": tried, "critical_omega": worst[1], "relative_margin": worst[0]}
