"""A lumped multiplicative input uncertainty that covers a box of the user's plant.

The route of MATLAB's ``ucover`` (Skogestad & Postlethwaite, *Multivariable
Feedback Control*, 2nd ed. 2005, sec. 7.4.3, "lumped multiplicative
uncertainty" from a set of plants): every plant ``P_p`` of the box is written as

    P_p = P_0 (1 + W Delta),      |Delta(e^{j w h})| <= 1

with ``P_0`` the sampled nominal plant.  The smallest radius at each frequency
is the relative error (S&P eq. 7.25)

    l(w) = max_p |(P_p(e^{j w h}) - P_0(e^{j w h})) / P_0(e^{j w h})|,

taken here over the box's corners and a seeded sample, every model the box's
function returns at each point, the measurement delay included (it cancels
when the delay is the nominal's), on a dense grid up to the Nyquist frequency
``pi / h`` refined at every member's modes.  The weight is a stable,
minimum-phase ``W(z)`` at ``h`` with ``|W(e^{j w h})| >= l(w)`` (S&P eq. 7.26):

1. a rational ``W_w(s)`` of the chosen order is fitted to ``log l`` in the
   w-plane ``s = (2/h)(z - 1)/(z + 1)`` (where ``|W(e^{j w h})| = |W_w(j (2/h)
   tan(w h / 2))|`` exactly), stable and minimum phase by its
   parametrization (:mod:`.scales`), under-coverage penalized
   :data:`UNDER_PENALTY` times more than over-coverage;
2. ``W`` is then multiplied by the factor that makes it cover ``l`` on the
   whole grid, times ``margin``: ``min_w |W| / l = margin`` (the cover's
   stated margin for the points it did not see);
3. ``W(z)`` is the bilinear image of ``W_w`` (poles and zeros mapped by
   ``z = (1 + s h/2) / (1 - s h/2)``, so inside the unit disk).

:meth:`MultiplicativeCover.covers` checks the cover a posteriori on other
points (a fresh sample): the worst ratio ``l / |W|``, below 1 when covered.

What the cover assumes.  The small-gain test of robust stability, ``|W T| < 1``
(S&P eq. 7.33), holds for a stable ``Delta``, so every member's poles on or
outside the unit circle must be the nominal's (they then cancel in ``P_p /
P_0``); a member with such a pole elsewhere (``l`` unbounded on the circle,
``Delta`` unstable outside it) is refused, and so is a nominal with a zero on
the unit circle (``P_0 = 0`` there).  Zeros of ``P_0`` outside the unit circle
(e.g. a sampling zero beyond ``-1``) are poles of ``Delta_p``: the
frequency-wise cover still holds but the small-gain argument no longer covers
that member exactly; the cover's table counts them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..result import DesignError

__all__ = ["CoverError", "MultiplicativeCover", "multiplicative_cover", "cover_grid",
           "relative_errors", "UNDER_PENALTY", "UNIT_CIRCLE_TOL"]

#: A pole or zero within this of ``|z| = 1`` lies on the unit circle.
UNIT_CIRCLE_TOL = 1e-8
#: Two poles on the unit circle closer than this are the same one (a double integrator
#: sampled by ZOH has its poles at ``1 +- 1e-9 j`` in floating point).
POLE_MATCH_TOL = 1e-6
#: Under-coverage of the fit (``|W| < l``) costs this many times over-coverage.
UNDER_PENALTY = 30.0
#: The fitted sections' frequencies stay below this multiple of the grid's first (warped)
#: frequency and below the grid's last: no root runs off towards ``z = -1``.
FIT_TOP = 1e7
#: Fitted data below this fraction of the largest relative error are raised to it.
ERROR_FLOOR = 1e-9
#: A pole or zero of modulus below this is at ``z = 0``: its angle is no mode frequency.
ZERO_MODULUS = 1e-6
#: The fit's start lies this far inside its bounds (``least_squares`` wants it strictly
#: inside).
BOUND_INSET = 1e-9
#: Floor of the log-frequency spacing that weights the fitted points.
SPACING_FLOOR = 1e-12


class CoverError(DesignError):
    """A box that no multiplicative cover represents, or bad cover settings (the message
    says which)."""


def cover_grid(h: float, n_grid: int = 600, omega_min: float | None = None) -> np.ndarray:
    """The cover's frequency grid (rad/s): log-spaced in the w-plane, then Nyquist.

    Points log-spaced in the warped frequency ``(2/h) tan(w h / 2)`` from
    ``omega_min`` (default ``1e-4 pi / h``) to ``1e3 (2/h)``, mapped back to
    ``w``, so they crowd towards ``pi / h`` where sampled plants change
    fastest, and ``pi / h`` itself last.

    Examples
    --------
    >>> w = cover_grid(1e-3, 200)
    >>> w.size, bool(np.isclose(w[0], 1e-4 * np.pi / 1e-3)), bool(w[-1] == np.pi / 1e-3)
    (200, True, True)
    """
    if not (isinstance(n_grid, (int, np.integer)) and n_grid >= 20):
        raise CoverError(f"n_grid must be an integer >= 20, got {n_grid!r}")
    nyquist = np.pi / h
    lo = 1e-4 * nyquist if omega_min is None else float(omega_min)
    if not (math.isfinite(lo) and 0 < lo < nyquist):
        raise CoverError(f"omega_min must lie in (0, pi/h = {nyquist:.6g}) rad/s, got "
                         f"{omega_min!r}")
    ww = np.logspace(np.log10(2 / h * np.tan(lo * h / 2)), np.log10(2e3 / h), n_grid - 1)
    return np.append(2 / h * np.arctan(ww * h / 2), nyquist)


def _poles(member) -> np.ndarray:
    return np.linalg.eigvals(member.matrices()[0])


def _mode_frequencies(member, omega) -> np.ndarray:
    """Frequencies (rad/s) of the member's sampled poles inside the grid's range."""
    p = _poles(member)
    w = np.abs(np.angle(p[np.abs(p) > ZERO_MODULUS])) / member.h
    return w[(w > omega[0]) & (w < omega[-1])]


def _nominal_zeros(nominal) -> np.ndarray:
    from ...analysis.zeros import transmission_zeros

    A, B, C, D = nominal.matrices()
    return transmission_zeros(A, B[:, :1], C[:1], D[:1, :1])


def _check_nominal(nominal) -> None:
    z = _nominal_zeros(nominal)
    on = z[np.abs(np.abs(z) - 1) <= UNIT_CIRCLE_TOL]
    if on.size:
        w = float(np.abs(np.angle(on[0])) / nominal.h)
        raise CoverError(f"the nominal plant {nominal.name!r} has a zero on the unit circle "
                         f"(z = {complex(on[0]):.6g}, omega = {w:.6g} rad/s): P0 = 0 there, so "
                         "the relative error (P - P0)/P0 is unbounded (S&P eq. 7.25); choose "
                         "another nominal")


def _check_member(member, nominal, nominal_poles) -> None:
    """Refuse a member whose poles on or outside the unit circle are not the nominal's."""
    free = list(nominal_poles[np.abs(nominal_poles) >= 1 - UNIT_CIRCLE_TOL])
    for p in _poles(member):
        if abs(p) < 1 - UNIT_CIRCLE_TOL:
            continue
        d = [abs(p - q) for q in free]
        if d and min(d) <= POLE_MATCH_TOL:
            free.pop(int(np.argmin(d)))
            continue
        where = "on" if abs(abs(p) - 1) <= UNIT_CIRCLE_TOL else "outside"
        raise CoverError(f"member {member.name!r} has a pole {where} the unit circle at "
                         f"z = {complex(p):.6g} that the nominal {nominal.name!r} lacks: the "
                         "relative error is unbounded there or Delta unstable (a multiplicative "
                         "cover with a stable Delta needs the nominal's poles on and outside "
                         "the unit circle in every member)")


def relative_errors(nominal, members, omega) -> np.ndarray:
    """``|P_p(e^{j w h}) / P_0(e^{j w h}) - 1|`` per member (rows) on ``omega`` (S&P eq. 7.25).

    Examples
    --------
    >>> import control
    >>> from robustdesign.analysis.models import plant_member
    >>> P0, P1 = (plant_member(control.tf([k], [1.0, 1.0]), 0.01) for k in (1.0, 1.2))
    >>> np.round(relative_errors(P0, [P1], [0.1, 10.0]), 9).tolist()
    [[0.2, 0.2]]
    """
    omega = np.asarray(omega, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        p0 = nominal.freqresp(omega)
        return np.array([np.abs(m.freqresp(omega) / p0 - 1.0) for m in members])


def _members(box, points) -> list:
    from ...analysis.models import PlantError

    out = []
    for t in points:
        try:
            out += box.members(t)
        except PlantError as exc:
            raise CoverError(f"box {box.name!r} at {box.label(t)}: {exc}") from None
    return out


def _nominal_of(box, nominal):
    if nominal is not None:
        return nominal
    models = _members(box, [np.zeros(box.dim)])
    if len(models) != 1:
        raise CoverError(f"the model of box {box.name!r} returns {len(models)} plants at the "
                         "nominal; pass nominal= (the FamilyMember to cover about)")
    return models[0]


def _fit(omega_w, target, spacing, order: int, shift: float, starts: int = 3):
    """``(num, den, rms)`` of the one-sided log-magnitude fit (module docstring, step 1).

    The sections' frequencies are kept between a tenth of the grid's first
    warped frequency and ``2e3 / h``'s share of it (:data:`FIT_TOP`), their
    damping in ``[0.02, 20]``, so no root runs off to where no data is.
    """
    from scipy.optimize import least_squares

    from .scales import log_magnitude, scale_polynomials

    if order == 0:
        return np.array([math.exp(target.max())]), np.array([1.0]), float(np.std(target))
    sw = np.sqrt(spacing / spacing.mean())
    big = np.flatnonzero(target >= target.max() - np.log(1e3))
    lw = np.log(omega_w)
    lo, hi = lw[big[0]], lw[big[-1]]
    wmin, wmax = lw[0] - np.log(10.0), min(lw[-1], lw[0] + np.log(FIT_TOP))
    zmin, zmax = np.log(0.02), np.log(20.0)
    lb, ub = [-np.inf], [np.inf]
    for _ in range(order // 2):
        lb += [zmin, wmin, zmin, wmin]
        ub += [zmax, wmax, zmax, wmax]
    lb += [wmin, wmin] * (order % 2)
    ub += [wmax, wmax] * (order % 2)
    lb, ub = np.array(lb), np.array(ub)
    rng = np.random.default_rng(0)

    def residual(theta):
        r = log_magnitude(theta, omega_w, order, shift) - target
        return np.where(r < 0, UNDER_PENALTY * r, sw * r)

    best = None
    for j in range(starts):
        centres = np.linspace(lo, hi, order + 2)[1:-1] + (rng.normal(0, 0.7, order) if j else 0)
        theta = [float(target.max())]
        for c in range(order // 2):
            theta += [np.log(0.5), centres[2 * c] - 0.5, np.log(0.3), centres[2 * c] + 0.3]
        if order % 2:
            theta += [centres[-1] - 0.5, centres[-1] + 0.5]
        x0 = np.clip(np.array(theta), lb + BOUND_INSET, ub - BOUND_INSET)
        res = least_squares(residual, x0, bounds=(lb, ub), method="trf", max_nfev=200)
        if best is None or res.cost < best.cost:
            best = res
    num, den = scale_polynomials(best.x, order, shift)
    r = log_magnitude(best.x, omega_w, order, shift) - target
    return num, den, float(np.sqrt(np.mean(r ** 2)))


def _discrete(num, den, h: float):
    """``(gain, zeros, poles)`` of ``W(z)``, the bilinear image of ``num/den`` (in s)."""
    zs, ps = np.roots(num), np.roots(den)
    zz, zp = (1 + zs * h / 2) / (1 - zs * h / 2), (1 + ps * h / 2) / (1 - ps * h / 2)
    w0 = np.polyval(num, 0.0) / np.polyval(den, 0.0)              # W_w(0) = W(z = 1)
    gain = float(np.real(w0 * np.prod(1 - zp) / np.prod(1 - zz)))
    return gain, zz, zp


def _magnitude(gain, zeros, poles, omega, h) -> np.ndarray:
    z = np.exp(1j * np.asarray(omega, dtype=float) * h)
    out = np.full(z.shape, abs(gain))
    for q in zeros:
        out *= np.abs(z - q)
    for q in poles:
        out /= np.abs(z - q)
    return out


@dataclass(frozen=True, eq=False)
class MultiplicativeCover:
    """A lumped multiplicative input uncertainty ``P = P0 (1 + W Delta)`` of a box.

    Built by :func:`multiplicative_cover` (module docstring).

    Attributes
    ----------
    box : str
        The box's name.
    nominal : FamilyMember
        ``P0``, the sampled nominal plant with its delay.
    omega : ndarray
        The grid (rad/s, up to and with ``pi / h``).
    errors : ndarray
        ``l(omega)``, the largest relative error over the members (S&P eq. 7.25).
    points : ndarray
        The normalized box points whose members ``errors`` covers.
    gain, zeros, poles
        ``W(z) = gain prod(z - zeros) / prod(z - poles)``, every root inside the unit circle.
    num_w, den_w : ndarray
        ``W_w(s)`` of the w-plane (descending powers), ``W(z) = W_w((2/h)(z-1)/(z+1))``.
    order : int
    margin : float
        ``min_omega |W| / l`` on the grid (the stated margin).
    scale : float
        The factor the fit was multiplied by (step 2; the margin included).
    fit_rms : float
        RMS of ``log |W_fit| - log l`` before the scaling.
    binding : tuple
        ``(member name, omega)`` where ``l / |W|`` is largest (``1 / margin``).
    h : float
    n_members : int
    """

    box: str
    nominal: object = field(repr=False)
    omega: np.ndarray = field(repr=False)
    errors: np.ndarray = field(repr=False)
    points: np.ndarray = field(repr=False)
    gain: float
    zeros: np.ndarray
    poles: np.ndarray
    num_w: np.ndarray = field(repr=False)
    den_w: np.ndarray = field(repr=False)
    order: int
    margin: float
    scale: float
    fit_rms: float
    binding: tuple
    h: float
    n_members: int

    @property
    def weight(self):
        """``W(z)`` as a python-control ``TransferFunction`` at ``dt = h``.

        Examples
        --------
        >>> c = _example()
        >>> c.weight.dt == c.h, c.weight.ninputs
        (True, 1)
        """
        import control

        return control.tf(self.gain * np.real(np.poly(self.zeros)),
                          np.real(np.poly(self.poles)), self.h)

    @property
    def weight_w(self):
        """``W_w(s)`` of the w-plane (python-control ``StateSpace``), for the generalized plant.

        Examples
        --------
        >>> _example().weight_w.nstates
        1
        """
        import control

        return control.ss(control.tf(self.num_w, self.den_w))

    def magnitude(self, omega) -> np.ndarray:
        """``|W(e^{j omega h})|``.

        Examples
        --------
        >>> c = _example()
        >>> bool(np.all(c.magnitude(c.omega) >= c.errors))
        True
        """
        return _magnitude(self.gain, self.zeros, self.poles, omega, self.h)

    @property
    def ratio(self) -> np.ndarray:
        """``l / |W|`` on the grid (at most ``1 / margin``).

        Examples
        --------
        >>> c = _example()
        >>> bool(np.isclose(c.ratio.max(), 1 / c.margin))
        True
        """
        return self.errors / self.magnitude(self.omega)

    def scaled(self, factor: float) -> "MultiplicativeCover":
        """This cover with ``W`` multiplied by ``factor`` (the margin with it).

        Examples
        --------
        >>> c = _example()
        >>> round(c.scaled(0.5).margin / c.margin, 12)
        0.5
        """
        f = float(factor)
        if not (math.isfinite(f) and f > 0):
            raise CoverError(f"scale factor must be positive and finite, got {factor!r}")
        return replace(self, gain=self.gain * f, num_w=self.num_w * f, margin=self.margin * f,
                       scale=self.scale * f)

    def covers(self, box, points) -> float:
        """The worst ratio ``l / |W|`` over the members of ``box`` at ``points``.

        An a-posteriori check, independent of the fit's data: the points are
        other ones (e.g. a fresh random sample), the grid is :attr:`omega`
        refined at each member's own modes, and ``|W|`` is python-control's
        evaluation of :attr:`weight`.  Below 1: every member is covered on the
        grid.

        Examples
        --------
        >>> c = _example()
        >>> box = _example_box()
        >>> bool(c.covers(box, box.sample(16, seed=7, method="uniform")) <= 1)
        True
        """
        W = self.weight
        worst = 0.0
        for m in _members(box, np.atleast_2d(np.asarray(points, dtype=float))):
            w = np.unique(np.concatenate([self.omega, _mode_frequencies(m, self.omega)]))
            mag = np.abs(np.asarray(W(np.exp(1j * w * self.h)))).ravel()
            with np.errstate(divide="ignore", invalid="ignore"):
                r = relative_errors(self.nominal, [m], w)[0] / mag
            if not np.all(np.isfinite(r)):
                return math.inf
            worst = max(worst, float(r.max()))
        return worst

    @property
    def nonminimum_zeros(self) -> int:
        """Zeros of ``P0`` outside the unit circle (poles of ``Delta``: module docstring).

        Examples
        --------
        >>> _example().nonminimum_zeros
        0
        """
        return int(np.sum(np.abs(_nominal_zeros(self.nominal)) > 1))

    def table(self) -> str:
        """The cover's figures, one per line.

        Examples
        --------
        >>> print(_example().table().splitlines()[0])
        multiplicative input cover of box 'lag' about 'lag a=1'
        """
        i = int(np.argmax(self.errors))
        w_dc, w_ny = self.magnitude([self.omega[0], np.pi / self.h])

        def roots(r):
            return ", ".join(f"{complex(q):.5g}" for q in r) or "-"

        rows = [("members covered (points)", f"{self.n_members} ({len(self.points)})"),
                ("grid", f"{self.omega.size} points, {self.omega[0]:.4g} .. pi/h = "
                         f"{np.pi / self.h:.6g} rad/s"),
                ("largest relative error l", f"{self.errors[i]:.4g} at {self.omega[i]:.4g} "
                                             "rad/s"),
                ("weight order", str(self.order)),
                ("|W| at the grid's start / at pi/h", f"{w_dc:.4g} / {w_ny:.4g}"),
                ("W(z) zeros", roots(self.zeros)), ("W(z) poles", roots(self.poles)),
                ("fit rms log error (before scaling)", f"{self.fit_rms:.3g}"),
                ("scale applied to the fit", f"{self.scale:.4g}"),
                ("margin min |W| / l", f"{self.margin:.4g}, binding at {self.binding[1]:.4g}"
                                       f" rad/s on {self.binding[0]!r}"),
                ("zeros of P0 outside |z| = 1", str(self.nonminimum_zeros))]
        width = max(len(k) for k, _ in rows)
        return "\n".join([f"multiplicative input cover of box {self.box!r} about "
                          f"{self.nominal.name!r}"] + [f"  {k:<{width}}  {v}" for k, v in rows])

    def __str__(self) -> str:
        return self.table()

    def plot(self, fig=None):
        """``l`` and ``|W|`` over frequency (:func:`robustdesign.plotting.mu.plot_cover`)."""
        from ...plotting.mu import plot_cover

        return plot_cover(self, fig)


def _check_settings(box, order, margin, shift) -> None:
    from ...analysis.model_box import ModelBox

    if not isinstance(box, ModelBox):
        hint = (" (a box of the definition: UncertaintyBox.from_benchmark(...).model_box())"
                if hasattr(box, "model_box") else "")
        raise CoverError(f"the box must be a ModelBox (UncertaintyBox.from_model), got "
                         f"{type(box).__name__}{hint}")
    if not (isinstance(order, (int, np.integer)) and 0 <= order <= 8):
        raise CoverError(f"the weight's order must be an integer in 0..8, got {order!r}")
    for name, v, low in (("margin", margin, 1.0), ("shift", shift, 0.0)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= low):
            raise CoverError(f"{name} must be a finite number >= {low:g}, got {v!r}")


def multiplicative_cover(box, order: int = 2, points=None, n_grid: int = 600,
                         margin: float = 1.05, samples: int = 32, shift: float = 0.0,
                         nominal=None, omega_min: float | None = None) -> MultiplicativeCover:
    """The lumped multiplicative input cover of a box (module docstring).

    Parameters
    ----------
    box : ModelBox
        A box of the user's plant (:meth:`UncertaintyBox.from_model`).
    order : int
        Order of ``W`` (0: a constant).
    points : array_like, optional
        Normalized points to cover; default every corner and ``samples``
        Sobol' points (seed 0): deterministic.
    n_grid : int
        Points of :func:`cover_grid` (each member's modes are added).
    margin : float
        ``min |W| / l`` on the grid, at least 1.
    samples : int
        Sobol' points beside the corners when ``points`` is None.
    shift : float
        Every pole and zero of ``W_w`` at or left of ``-shift`` (rad/s): for a
        design with that prescribed degree of stability.
    nominal : FamilyMember, optional
        ``P0`` (default: the box's nominal point).
    omega_min : float, optional
        The grid's first frequency (default ``1e-4 pi / h``).

    Returns
    -------
    MultiplicativeCover

    Raises
    ------
    CoverError
        A nominal with a zero on the unit circle, a member with a pole on or
        outside the unit circle the nominal lacks, a relative error that is
        not finite, a model the box cannot sample, bad settings.

    Examples
    --------
    S&P's first-order plant with an uncertain gain: the relative error is
    ``|k / k0 - 1|`` at every frequency, so a constant weight covers it:

    >>> c = multiplicative_cover(_example_box(), order=0, margin=1.0)
    >>> round(float(c.errors.max()), 6), round(float(c.magnitude([1.0])[0]), 6)
    (0.2, 0.2)
    """
    _check_settings(box, order, margin, shift)
    P0 = _nominal_of(box, nominal)
    _check_nominal(P0)
    pts = (np.vstack([box.corners(), box.sample(samples, seed=0)]) if points is None
           else np.atleast_2d(np.asarray(points, dtype=float)))
    members = _members(box, pts)
    p0 = _poles(P0)
    omega = cover_grid(box.h, n_grid, omega_min)
    extra = [_mode_frequencies(m, omega) for m in members + [P0]]
    z0 = _nominal_zeros(P0)
    extra.append(np.abs(np.angle(z0[np.abs(z0) > ZERO_MODULUS])) / box.h)
    omega = np.unique(np.concatenate([omega] + [e[(e > omega[0]) & (e < omega[-1])]
                                               for e in extra]))
    for m in members:
        _check_member(m, P0, p0)
    rel = relative_errors(P0, members, omega)
    if not np.all(np.isfinite(rel)):
        j = int(np.flatnonzero(~np.all(np.isfinite(rel), axis=0))[0])
        raise CoverError(f"the relative error is not finite at {omega[j]:.6g} rad/s: the "
                         "nominal's response vanishes there")
    return _build(box, P0, omega, rel, pts, members, order, margin, shift)


def _build(box, P0, omega, rel, pts, members, order, margin, shift) -> MultiplicativeCover:
    """Fit, scale and map the weight (module docstring, steps 1 to 3)."""
    h = box.h
    errors = rel.max(axis=0)
    if not errors.max() > 0:
        raise CoverError(f"every member of box {box.name!r} equals the nominal: there is no "
                         "uncertainty to cover")
    inside = omega < np.pi / h
    ww = 2 / h * np.tan(omega[inside] * h / 2)
    target = np.log(np.maximum(errors[inside], ERROR_FLOOR * errors.max()))
    lw = np.log(omega[inside])
    spacing = np.gradient(lw) if lw.size > 1 else np.ones(1)
    num, den, rms = _fit(ww, target, np.maximum(spacing, SPACING_FLOOR), int(order), float(shift))
    gain, zz, zp = _discrete(num, den, h)
    if np.any(np.abs(zp) >= 1) or np.any(np.abs(zz) >= 1):
        raise CoverError("the fitted weight is not stable and minimum phase (a root on the "
                         "unit circle); try another order")
    ratio = errors / _magnitude(gain, zz, zp, omega, h)
    scale = float(margin * ratio.max())
    k = int(np.argmax(ratio))
    who = members[int(np.argmax(rel[:, k]))].name
    return MultiplicativeCover(box.name, P0, omega, errors, pts, gain * scale, zz, zp,
                               np.asarray(num) * scale, np.asarray(den), int(order),
                               float(margin), scale, rms, (who, float(omega[k])), h,
                               len(members))


def _example_box():
    """A lag ``a / (s + 1)`` with ``a`` in [0.8, 1.2], h = 0.01 (doctests)."""
    import control

    from ...analysis.model_box import ModelBox

    return ModelBox(lambda a: control.tf([a], [1.0, 1.0]), {"a": (0.8, 1.2)}, h=0.01,
                    name="lag")


def _example() -> MultiplicativeCover:
    """A first-order cover of :func:`_example_box` on a small grid (doctests)."""
    return multiplicative_cover(_example_box(), order=1, n_grid=60, samples=4)
