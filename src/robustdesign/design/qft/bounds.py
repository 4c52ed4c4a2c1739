"""QFT bounds on the nominal open loop ``L0`` from templates and closed-loop specs.

Every specification used here is a weighted bound on a closed-loop transfer
that is a bilinear (Moebius) function of the loop.  With ``L = L0 r_i``,
``r_i = P_i / P_0`` for template point ``i``, each reads::

    |H_i(L0)| = |alpha_i + beta_i L0| / |gamma_i + delta_i L0|  <=  W(omega)

============================  =========================  =====================
spec                          ``H``                      ``alpha, beta, gamma, delta``
============================  =========================  =====================
:class:`RobustStability`      ``T = L / (1 + L)``        ``0, r, 1, r``
:class:`Sensitivity`          ``S = 1 / (1 + L)``        ``1, 0, 1, r``
:class:`InputDisturbance`     ``P_ow / (1 + L)``         ``P_ow, 0, 1, r``
:class:`ToolDisturbance`      ``z / v`` (below)          ``P_zv, b_i, 1, r``
:class:`ControlEffort`        ``C / (1 + L)``            ``0, 1 / P_0, 1, r``
============================  =========================  =====================

(``P_ow`` is the plant from the motor disturbance ``w`` to the output ``o``;
for the tool disturbance ``z/v = (P_zv + C (P_zv P - P_zu P_yv)) / (1 + L)``,
so ``b_i = (P_zv P - P_zu P_yv)_i / P_0``.)  Writing ``L0 = m e^{j phi}`` and
squaring, the spec at one template point is the quadratic inequality in the
magnitude ``m`` (Chait & Yaniv 1993, "Multi-input/single-output computer-aided
control design using the quantitative feedback theory", Int. J. Robust
Nonlinear Control 3, eq. 7-9)::

    a m^2 + b m + c >= 0,   a = W^2 |delta|^2 - |beta|^2,
                            b = 2 Re((W^2 conj(gamma) delta - conj(alpha) beta) e^{j phi}),
                            c = W^2 |gamma|^2 - |alpha|^2

whose solution set on ``m > 0`` is at most two intervals.  The bound at the
phase ``phi`` is the intersection over all template points (the worst point
decides at every magnitude): the standard QFT bound algorithm (Borghesani,
Chait & Yaniv, *QFT Toolbox*, ch. 3), solved here in closed form rather than
by bisection, so the allowed magnitudes are exact to rounding and
multi-valued bounds (allowed above *and* below a forbidden band, or only
inside a band) come out as they are.  Bounds of several specs intersect
(:class:`BoundSet`).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from .templates import Templates

__all__ = ["Spec", "RobustStability", "Sensitivity", "InputDisturbance", "ToolDisturbance",
           "ControlEffort", "Bound", "BoundSet", "allowed_magnitudes", "compute_bounds"]

#: Default phase grid of the bounds (deg): 2 deg steps over one turn.
PHASES = np.arange(-360.0, 0.0, 2.0)


# -- specifications ------------------------------------------------------------
@dataclass(frozen=True)
class Spec:
    """A bound ``|H(L)| <= W(omega)`` on a closed-loop transfer (see the module doc).

    Parameters
    ----------
    weight : float, array_like or callable
        ``W``: a constant, one value per design frequency, or a function of
        ``omega`` (rad/s) returning an array.  ``inf`` switches the spec off
        at a frequency.
    omega_range : (float, float)
        The spec applies at design frequencies in ``[lo, hi]`` only.
    name : str
        Label for tables and plots.

    Examples
    --------
    Subclasses give the bilinear coefficients; a spec with a weight that
    depends on frequency:

    >>> s = Sensitivity(lambda w: 1.0 + w / 100.0)
    >>> s.weight_at([0.0, 100.0])
    array([1., 2.])
    """

    weight: float | Sequence[float] | Callable = 1.0
    omega_range: tuple = (0.0, np.inf)
    name: str = "spec"

    def weight_at(self, omega) -> np.ndarray:
        """``W`` at the frequencies ``omega`` (``inf`` outside ``omega_range``).

        Examples
        --------
        >>> Sensitivity(2.0, omega_range=(1.0, 10.0)).weight_at([0.5, 5.0])
        array([inf,  2.])
        """
        omega = np.asarray(omega, dtype=float)
        w = np.asarray(self.weight(omega) if callable(self.weight) else self.weight, float)
        if w.ndim and w.shape != omega.shape:
            raise ValueError(f"spec {self.name!r}: an array weight needs one value per "
                             f"frequency ({omega.size}), got {w.size}; pass a function of "
                             "omega to use other frequencies")
        w = np.broadcast_to(w, omega.shape).copy()
        if np.any(~(w > 0)):
            raise ValueError(f"spec {self.name!r}: weights must be positive, got {w}")
        lo, hi = self.omega_range
        w[(omega < lo) | (omega > hi)] = np.inf
        return w

    def coefficients(self, t: Templates):
        """``alpha, beta, gamma, delta``, arrays (n_points, n_freq) (module doc).

        Examples
        --------
        >>> from robustdesign.analysis.family import PlantFamily
        >>> t = Templates.from_family(PlantFamily.from_benchmark(sets=("nom",)), [10.0])
        >>> al, be, ga, de = RobustStability().coefficients(t)
        >>> bool(np.all(al == 0) and np.allclose(de, t.ratio()))
        True
        """
        raise NotImplementedError(f"{type(self).__name__} defines no coefficients; use a "
                                  "subclass such as RobustStability or Sensitivity")

    def transfer(self, t: Templates, L0) -> np.ndarray:
        """``|H_i|`` at every template point for the nominal loop values ``L0`` (n_freq,).

        Examples
        --------
        >>> from robustdesign.analysis.family import PlantFamily
        >>> t = Templates.from_family(PlantFamily.from_benchmark(sets=("nom",)), [10.0])
        >>> L0 = np.array([1.0 + 0j])
        >>> bool(np.isclose(Sensitivity().transfer(t, L0)[t.nominal, 0], 0.5))
        True
        """
        al, be, ga, de = self.coefficients(t)
        L0 = np.asarray(L0, dtype=complex)
        return np.abs(al + be * L0) / np.abs(ga + de * L0)

    def margin(self, t: Templates, L0) -> np.ndarray:
        """Spec margin ``20 log10(W / |H_i|)`` (dB) per point and frequency; ``>= 0`` holds.

        Examples
        --------
        >>> from robustdesign.analysis.family import PlantFamily
        >>> t = Templates.from_family(PlantFamily.from_benchmark(sets=("nom",)), [10.0])
        >>> m = Sensitivity(1.0).margin(t, np.array([1.0 + 0j]))  # |S| = 1/2 at the nominal
        >>> round(float(m[t.nominal, 0]), 3)
        6.021
        """
        with np.errstate(divide="ignore"):
            return 20 * np.log10(self.weight_at(t.omega) / self.transfer(t, L0))


@dataclass(frozen=True)
class RobustStability(Spec):
    """``|T| = |L / (1 + L)| <= mu`` at every template point.

    ``mu`` guarantees a gain margin ``1 + 1/mu`` and a phase margin
    ``2 arcsin(1 / (2 mu))`` (Borghesani et al., eq. 3.2).

    Examples
    --------
    >>> round(RobustStability(1.3).gain_margin_db, 2), round(RobustStability(1.3).phase_margin_deg, 1)
    (4.96, 45.2)
    """

    weight: float | Sequence[float] | Callable = 1.3
    name: str = "|T| <= mu"

    @property
    def gain_margin_db(self) -> float:
        """Smallest gain margin implied by a constant ``mu`` (dB); example in the class."""
        return float(20 * np.log10(1 + 1 / float(np.min(self.weight))))

    @property
    def phase_margin_deg(self) -> float:
        """Smallest phase margin implied by a constant ``mu`` (deg); example in the class."""
        return float(np.degrees(2 * np.arcsin(0.5 / float(np.min(self.weight)))))

    def coefficients(self, t):
        """See :meth:`Spec.coefficients` and the table of the module doc."""
        r = t.ratio()
        return np.zeros_like(r), r, np.ones_like(r), r


@dataclass(frozen=True)
class Sensitivity(Spec):
    """``|S| = |1 / (1 + L)| <= W``: rejection of a disturbance at the plant output.

    Examples
    --------
    >>> Sensitivity(2.0).name
    '|S| <= W'
    """

    weight: float | Sequence[float] | Callable = 2.0
    name: str = "|S| <= W"

    def coefficients(self, t):
        """See :meth:`Spec.coefficients` and the table of the module doc."""
        r = t.ratio()
        return np.ones_like(r), np.zeros_like(r), np.ones_like(r), r


@dataclass(frozen=True)
class InputDisturbance(Spec):
    """``|P_ow / (1 + L)| <= W``: motor-torque disturbance ``w`` to output ``o``.

    Parameters
    ----------
    output : {"y", "z"}
        ``"y"`` the (delayed, measured) motor angle, ``G / (1 + L)`` of the
        classic QFT input-disturbance problem; ``"z"`` the tool position.

    Examples
    --------
    >>> InputDisturbance(1e-4, output="z").name
    '|P_zw/(1+L)| <= W'
    """

    weight: float | Sequence[float] | Callable = 1.0
    name: str = ""
    output: str = "y"

    def __post_init__(self):
        if self.output not in ("y", "z"):
            raise ValueError(f"output must be 'y' or 'z', got {self.output!r}")
        if not self.name:
            object.__setattr__(self, "name", f"|P_{self.output}w/(1+L)| <= W")

    def coefficients(self, t):
        """See :meth:`Spec.coefficients` and the table of the module doc."""
        r = t.ratio()
        if self.output == "y":
            al = t.points
        else:
            if "zu" not in t.channels:
                raise ValueError("templates lack channel 'zu' (build them with it)")
            al = t.channels["zu"]
        return al, np.zeros_like(r), np.ones_like(r), r


@dataclass(frozen=True)
class ToolDisturbance(Spec):
    """``|z / v| <= W``: tool-torque disturbance ``v`` to tool position ``z``.

    ``z / v = (P_zv + C (P_zv P - P_zu P_yv)) / (1 + L)`` (module doc).

    Examples
    --------
    >>> ToolDisturbance(1e-3).name
    '|z/v| <= W'
    """

    weight: float | Sequence[float] | Callable = 1.0
    name: str = "|z/v| <= W"

    def coefficients(self, t):
        """See :meth:`Spec.coefficients` and the table of the module doc."""
        for c in ("zv", "zu", "yv"):
            if c not in t.channels:
                raise ValueError(f"templates lack channel {c!r} (build them with it)")
        r = t.ratio()
        ch = t.channels
        be = (ch["zv"] * t.points - ch["zu"] * ch["yv"]) / t.p0
        return ch["zv"], be, np.ones_like(r), r


@dataclass(frozen=True)
class ControlEffort(Spec):
    """``|C / (1 + L)| <= W``: torque per unit of measurement noise (or of ``y`` demand).

    Examples
    --------
    >>> ControlEffort(300.0).weight_at([1.0])
    array([300.])
    """

    weight: float | Sequence[float] | Callable = 1.0
    name: str = "|C/(1+L)| <= W"

    def coefficients(self, t):
        """See :meth:`Spec.coefficients` and the table of the module doc."""
        r = t.ratio()
        return np.zeros_like(r), np.ones_like(r) / t.p0, np.ones_like(r), r


# -- the bound algorithm -------------------------------------------------------
def _quadratic(coef, weight, k: int, phase_rad):
    """``a, b, c`` of the quadratic inequality per template point at frequency ``k``.

    ``coef`` is ``spec.coefficients(t)``, ``weight`` is ``spec.weight_at(t.omega)``;
    ``phase_rad`` a scalar or an array broadcasting against the points (n_points,).
    """
    al, be, ga, de = (x[:, k] for x in coef)
    W2 = weight[k] ** 2
    e = np.exp(1j * np.asarray(phase_rad, dtype=float))
    shape = np.broadcast_shapes(e.shape, al.shape)
    if not np.isfinite(W2):  # spec off at this frequency: 0 m^2 + 0 m + 1 >= 0
        return np.zeros(shape), np.zeros(shape), np.ones(shape)
    a = np.broadcast_to(W2 * np.abs(de) ** 2 - np.abs(be) ** 2, shape)
    b = 2 * np.real((W2 * np.conj(ga) * de - np.conj(al) * be) * e)
    c = np.broadcast_to(W2 * np.abs(ga) ** 2 - np.abs(al) ** 2, shape)
    return a, b, c


def allowed_magnitudes(a, b, c) -> np.ndarray:
    """Magnitudes ``m > 0`` with ``a_i m^2 + b_i m + c_i >= 0`` for every ``i``.

    Parameters
    ----------
    a, b, c : array_like
        Coefficients, one per template point.

    Returns
    -------
    ndarray, shape (n, 2)
        Disjoint allowed intervals ``[lo, hi]`` of ``m`` in increasing order
        (``hi`` may be ``inf``); empty if no magnitude is allowed.

    Examples
    --------
    ``m^2 - 3 m + 2 >= 0`` (outside [1, 2]) and ``-m + 4 >= 0``:

    >>> allowed_magnitudes([1.0, 0.0], [-3.0, -1.0], [2.0, 4.0])
    array([[0., 1.],
           [2., 4.]])
    """
    lo, hi = _forbidden(*(np.atleast_1d(np.asarray(x, dtype=float)) for x in (a, b, c)))
    return _complement(lo.ravel(), hi.ravel())


def _forbidden(a, b, c):
    """Per point, two open intervals ``(lo, hi)`` of ``m >= 0`` where the quadratic is < 0.

    Arrays of shape (..., 2); an empty interval has ``lo = hi = 0``.
    """
    inf = np.inf
    disc = b * b - 4 * a * c
    real = disc > 0
    sq = np.sqrt(np.where(real, disc, 0.0))
    q = -0.5 * (b + np.where(b >= 0, sq, -sq))
    with np.errstate(divide="ignore", invalid="ignore"):
        r1 = np.where(a != 0, q / np.where(a != 0, a, 1.0), 0.0)
        r2 = np.where(q != 0, c / np.where(q != 0, q, 1.0), 0.0)
        lin = np.where(b != 0, -c / np.where(b != 0, b, 1.0), 0.0)
    rmin, rmax = np.minimum(r1, r2), np.maximum(r1, r2)
    zero = np.zeros_like(a)
    # (lo1, hi1), (lo2, hi2) per case; start empty
    lo1, hi1, lo2, hi2 = zero.copy(), zero.copy(), zero.copy(), zero.copy()
    s = (a > 0) & real                      # forbidden between the roots
    lo1, hi1 = np.where(s, rmin, lo1), np.where(s, rmax, hi1)
    s = (a < 0) & real                      # allowed between the roots only
    hi1 = np.where(s, rmin, hi1)
    lo2, hi2 = np.where(s, rmax, lo2), np.where(s, inf, hi2)
    s = ((a < 0) & ~real) | ((a == 0) & (b == 0) & (c < 0))   # nothing allowed
    hi1 = np.where(s, inf, hi1)
    s = (a == 0) & (b > 0)                  # b m + c >= 0: m >= -c/b
    hi1 = np.where(s, lin, hi1)
    s = (a == 0) & (b < 0)                  # m <= -c/b
    lo1, hi1 = np.where(s, lin, lo1), np.where(s, inf, hi1)
    return np.stack([lo1, lo2], -1), np.stack([hi1, hi2], -1)


def _complement(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``(0, inf)`` minus the union of the open intervals ``(lo_i, hi_i)``."""
    keep = hi > np.maximum(lo, 0.0)
    lo, hi = np.maximum(lo[keep], 0.0), hi[keep]
    if lo.size == 0:
        return np.array([[0.0, np.inf]])
    order = np.argsort(lo, kind="stable")
    lo, hi = lo[order], hi[order]
    reach = np.maximum.accumulate(hi)              # right end of the union so far
    prev = np.concatenate([[0.0], reach[:-1]])
    gap = lo > prev
    out = np.column_stack([prev[gap], lo[gap]])
    if reach[-1] < np.inf:
        out = np.vstack([out, [[reach[-1], np.inf]]])
    return out.reshape(-1, 2)


def _complement_rows(lo: np.ndarray, hi: np.ndarray) -> list:
    """:func:`_complement` of every row of ``lo``, ``hi`` (shape (rows, n)), vectorized."""
    empty = ~(hi > np.maximum(lo, 0.0))
    lo = np.where(empty, 0.0, np.maximum(lo, 0.0))
    hi = np.where(empty, 0.0, hi)
    order = np.argsort(lo, axis=1, kind="stable")
    lo, hi = np.take_along_axis(lo, order, 1), np.take_along_axis(hi, order, 1)
    reach = np.maximum.accumulate(hi, axis=1)
    prev = np.concatenate([np.zeros((lo.shape[0], 1)), reach[:, :-1]], axis=1)
    gap = lo > prev
    out = []
    for r in range(lo.shape[0]):
        iv = np.column_stack([prev[r, gap[r]], lo[r, gap[r]]])
        if reach[r, -1] < np.inf:
            iv = np.vstack([iv, [[reach[r, -1], np.inf]]])
        out.append(iv.reshape(-1, 2))
    return out


def _to_db(m: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore"):
        return 20 * np.log10(m)


def _intersect(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Intersection of two sorted lists of disjoint closed intervals (n, 2)."""
    out, i, j = [], 0, 0
    while i < len(x) and j < len(y):
        lo, hi = max(x[i, 0], y[j, 0]), min(x[i, 1], y[j, 1])
        if lo <= hi:
            out.append((lo, hi))
        if x[i, 1] < y[j, 1]:
            i += 1
        else:
            j += 1
    return np.array(out, float).reshape(-1, 2)


@dataclass(frozen=True, eq=False)
class Bound:
    """The bound of one spec on ``L0`` at every design frequency.

    Attributes
    ----------
    spec : Spec
    templates : Templates
    phases : ndarray
        Phase grid (deg) of :attr:`allowed`.
    allowed : tuple
        ``allowed[k][p]``: array (n, 2) of the allowed intervals of
        ``|L0|`` in dB at frequency ``k`` and phase ``phases[p]``
        (``-inf``/``inf`` for unbounded ends).

    Examples
    --------
    >>> from robustdesign.analysis.family import PlantFamily
    >>> t = Templates.from_family(PlantFamily.from_benchmark(sets=("nom",)), [10.0, 300.0])
    >>> b = Bound.compute(RobustStability(1.3), t)
    >>> b.allowed[0][90].round(1)  # at -180 deg: multi-valued, above or below a band
    array([[-inf, -7. ],
           [12.7,  inf]])

    (A single point at -180 deg gives ``m <= mu/(1+mu)`` or ``m >= mu/(mu-1)``:
    -4.96 dB and 12.7 dB; the template's spread widens the band.)
    """

    spec: Spec
    templates: Templates
    phases: np.ndarray
    allowed: tuple
    _coef: tuple = field(default=None, repr=False)
    _weight: np.ndarray = field(default=None, repr=False)

    def __post_init__(self):
        if self._coef is None:
            object.__setattr__(self, "_coef", self.spec.coefficients(self.templates))
            object.__setattr__(self, "_weight", self.spec.weight_at(self.templates.omega))

    @classmethod
    def compute(cls, spec: Spec, templates: Templates, phases=None) -> "Bound":
        """Allowed magnitudes at every design frequency and grid phase (module doc).

        Examples
        --------
        >>> from robustdesign.analysis.family import PlantFamily
        >>> t = Templates.from_family(PlantFamily.from_benchmark(sets=("nom",)), [10.0, 50.0])
        >>> b = Bound.compute(Sensitivity(2.0), t, phases=[-180.0, -90.0])
        >>> len(b.allowed), len(b.allowed[0])  # frequencies x phases
        (2, 2)
        """
        phases = PHASES if phases is None else np.asarray(phases, dtype=float)
        rad = np.radians(phases)[:, None]
        coef, weight = spec.coefficients(templates), spec.weight_at(templates.omega)
        allowed = []
        for k in range(templates.omega.size):
            lo, hi = _forbidden(*_quadratic(coef, weight, k, rad))  # (n_phase, n_pts, 2)
            allowed.append(tuple(_to_db(a) for a in _complement_rows(
                lo.reshape(lo.shape[0], -1), hi.reshape(hi.shape[0], -1))))
        return cls(spec, templates, phases, tuple(allowed), coef, weight)

    @property
    def omega(self) -> np.ndarray:
        """The design frequencies (rad/s)."""
        return self.templates.omega

    def intervals(self, k: int, phase_deg: float) -> np.ndarray:
        """Exact allowed ``|L0|`` intervals (dB) at frequency ``k`` and any phase.

        Examples
        --------
        >>> from robustdesign.analysis.family import PlantFamily
        >>> t = Templates.from_family(PlantFamily.from_benchmark(sets=("nom",)), [10.0])
        >>> Bound.compute(Sensitivity(2.0), t).intervals(0, 0.0)  # |1+L| >= 1/2: all of it
        array([[-inf,  inf]])
        """
        return _to_db(allowed_magnitudes(*_quadratic(self._coef, self._weight, k,
                                                     np.radians(phase_deg))))

    def margin(self, L0) -> np.ndarray:
        """Worst spec margin (dB) over the template points per frequency, for ``L0`` (n_freq,).

        ``>= 0`` exactly when ``L0`` lies outside (on the allowed side of) the
        bound; its size says how far the worst point is from the spec.

        Examples
        --------
        >>> from robustdesign.analysis.family import PlantFamily
        >>> t = Templates.from_family(PlantFamily.from_benchmark(sets=("nom",)), [10.0])
        >>> b = Bound.compute(RobustStability(1.3), t)
        >>> b.margin([100.0 + 0j]) > 0, b.satisfied([-1.2 + 0j])  # far away / next to -1
        (array([ True]), array([False]))
        """
        al, be, ga, de = self._coef
        L0 = np.asarray(L0, dtype=complex)
        with np.errstate(divide="ignore"):
            H = np.abs(al + be * L0) / np.abs(ga + de * L0)
            return (20 * np.log10(self._weight / H)).min(axis=0)

    def satisfied(self, L0) -> np.ndarray:
        """Whether ``L0`` meets the bound at each design frequency (example: :meth:`margin`)."""
        return self.margin(L0) >= 0


@dataclass(frozen=True, eq=False)
class BoundSet:
    """Several bounds on the same ``L0`` at the same design frequencies; their intersection.

    Examples
    --------
    >>> from robustdesign.analysis.family import PlantFamily
    >>> t = Templates.from_family(PlantFamily.from_benchmark(sets=("nom",)), [10.0])
    >>> bs = compute_bounds([RobustStability(1.3), Sensitivity(2.0)], t)
    >>> len(bs), bs.allowed(0, 90).shape[1]
    (2, 2)
    """

    bounds: tuple = field(default_factory=tuple)

    def __post_init__(self):
        bounds = tuple(self.bounds)
        if not bounds:
            raise ValueError("a BoundSet needs at least one bound")
        w = bounds[0].omega
        for b in bounds[1:]:
            if not np.array_equal(b.omega, w) or not np.array_equal(b.phases, bounds[0].phases):
                raise ValueError("bounds to intersect need the same frequencies and phases")
        object.__setattr__(self, "bounds", bounds)

    def __len__(self) -> int:
        return len(self.bounds)

    def __iter__(self):
        return iter(self.bounds)

    @property
    def omega(self) -> np.ndarray:
        """The design frequencies (rad/s)."""
        return self.bounds[0].omega

    @property
    def phases(self) -> np.ndarray:
        """The phase grid (deg) of :meth:`allowed`."""
        return self.bounds[0].phases

    def allowed(self, k: int, p: int) -> np.ndarray:
        """Intersection of every bound's allowed intervals (dB) at frequency ``k``, phase index ``p``.

        Examples
        --------
        >>> from robustdesign.analysis.family import PlantFamily
        >>> t = Templates.from_family(PlantFamily.from_benchmark(sets=("nom",)), [10.0])
        >>> bs = compute_bounds([RobustStability(1.3), Sensitivity(1.5)], t)
        >>> p = int(np.argmin(abs(bs.phases + 180)))
        >>> bs.allowed(0, p).round(1)  # |S| <= 1.5 narrows the low branch of |T| <= 1.3
        array([[ -inf, -11.6],
               [ 12.7,   inf]])
        """
        out = self.bounds[0].allowed[k][p]
        for b in self.bounds[1:]:
            out = _intersect(out, b.allowed[k][p])
        return out

    def forbidden(self, k: int, p: int) -> np.ndarray:
        """Complement of :meth:`allowed` (dB intervals, ``-inf``/``inf`` ends): where ``L0``
        must not be at frequency ``k``, phase index ``p``.

        Examples
        --------
        >>> from robustdesign.analysis.family import PlantFamily
        >>> t = Templates.from_family(PlantFamily.from_benchmark(sets=("nom",)), [10.0])
        >>> compute_bounds([RobustStability(1.3)], t).forbidden(0, 90).round(1)
        array([[-7. , 12.7]])
        """
        a = self.allowed(k, p)
        edges = np.concatenate([[-np.inf], a.ravel(), [np.inf]]).reshape(-1, 2)
        return edges[edges[:, 1] > edges[:, 0]]

    def margins(self, L0) -> np.ndarray:
        """Worst spec margin (dB) per bound and frequency, shape (n_bounds, n_freq).

        Examples
        --------
        >>> from robustdesign.analysis.family import PlantFamily
        >>> t = Templates.from_family(PlantFamily.from_benchmark(sets=("nom",)), [10.0, 30.0])
        >>> bs = compute_bounds([RobustStability(1.3), Sensitivity(1.5)], t)
        >>> bs.margins([100.0, 100.0]).shape, bool(bs.satisfied([100.0, 100.0]).all())
        ((2, 2), True)
        >>> print(bs.table([100.0, 100.0]).splitlines()[0])
        QFT bounds: |T| <= mu; |S| <= W
        """
        return np.array([b.margin(L0) for b in self.bounds])

    def margin(self, L0) -> np.ndarray:
        """Worst spec margin over every bound, per frequency (``>= 0``: all met); see :meth:`margins`."""
        return self.margins(L0).min(axis=0)

    def satisfied(self, L0) -> np.ndarray:
        """Whether ``L0`` meets every bound, per frequency; see :meth:`margins`."""
        return self.margin(L0) >= 0

    def table(self, L0=None) -> str:
        """Bounds and, given ``L0``, the worst margin of each (dB) per frequency; see :meth:`margins`."""
        names = [b.spec.name for b in self.bounds]
        lines = ["QFT bounds: " + "; ".join(names)]
        if L0 is not None:
            m = self.margins(L0)
            lines.append(f"  {'omega':>9} " + " ".join(f"{i:>10d}" for i in range(len(names))))
            for k, w in enumerate(self.omega):
                lines.append(f"  {w:9.4g} " + " ".join(
                    f"{v:10.2f}" if np.isfinite(v) else f"{'-':>10}" for v in m[:, k]))
        return "\n".join(lines)


def compute_bounds(specs, templates, phases=None) -> BoundSet:
    """Bounds of several specs, each on ``templates`` or on its own templates.

    Parameters
    ----------
    specs : iterable of Spec or (Spec, Templates)
        A spec alone uses ``templates``; a pair brings its own (for example
        the family with the loop gain x2.5 for a stability spec).
    templates : Templates
    phases : array_like, optional
        Phase grid (deg); default 2 deg steps over [-360, 0).

    Examples
    --------
    >>> from robustdesign.analysis.family import PlantFamily
    >>> t = Templates.from_family(PlantFamily.from_benchmark(sets=("nom",)), [10.0])
    >>> bs = compute_bounds([Sensitivity(2.0), (RobustStability(2.0), t.scaled(2.5))], t)
    >>> [len(b.templates) for b in bs]
    [5, 6]
    """
    out = []
    for s in specs:
        spec, tpl = s if isinstance(s, tuple) else (s, templates)
        if not np.array_equal(tpl.omega, templates.omega):
            raise ValueError(f"templates of spec {spec.name!r} have other design frequencies")
        out.append(Bound.compute(spec, tpl, phases))
    return BoundSet(tuple(out))
