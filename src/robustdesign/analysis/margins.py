"""Stability margins of the sampled loop ``L = C(z) G(z) z^-d`` over a plant family.

The benchmark closes the loop with ``u = C e``, ``e = -y`` (delayed), so the
loop is negative feedback around ``L`` (``FamilyMember.freqresp`` already
contains the delay).  For each member::

    gain margins    every crossing of the negative real axis, L(w) = -1/k:
                    the loop gain k at which a closed-loop pole reaches the
                    unit circle.  Stability cannot change between two such k,
                    so the stable range around k = 1 is (lower, upper) with
                    lower = the largest crossing k < 1 (0 if none) and
                    upper = the smallest crossing k > 1 (inf if none)
                    (the loop is conditionally stable when lower > 0).
    phase margins   at every crossover |L(w)| = 1: 180 deg + arg L, wrapped to
                    (-180, 180]; the margin is the smallest |.|.
    delay margin    the smallest extra delay tau with L(w) e^{-j w tau} = -1:
                    min over crossovers of ((arg L + 180 deg) mod 360 deg) / w,
                    in s and in samples (tau / h); exact for whole samples,
                    where e^{-j w k h} = z^-k on the unit circle.
    disk margin     symmetric (skew sigma = 0, Seiler, Packard & Gahinet 2020,
                    eq. 9 and 14): alpha = 1 / max_w |S - 1/2| = 2 / max |S - T|;
                    the loop tolerates simultaneous gain changes in
                    [(2 - alpha)/(2 + alpha), (2 + alpha)/(2 - alpha)] and phase
                    changes of +-2 atan(alpha / 2).
    Ms, Mt          peaks of |S| = |1/(1 + L)| and |T| = |L/(1 + L)|.

Frequencies: a log grid from ``omega_min`` to the Nyquist frequency ``pi/h``
(included: L is real there), densified around every lightly damped pole and
zero of plant and controller; each sign change on the grid and each peak is
refined on the exact response by zooming into its bracket, all brackets of a
loop together, one batched evaluation per round.
Each member is cross-checked by closed-loop poles
(:func:`robustdesign.sampled.closed_loop_matrix`): stability at
k = 1, and a pole crossing the unit circle between ``k (1 - eps)`` and
``k (1 + eps)`` at both gain margins and between ``tau (1 - eps)`` and
``tau (1 + eps)`` of the delay margin, the fractional delay realized by a
Thiran all-pass (:func:`robustdesign.analysis.convert.fractional_delay`;
the check is skipped where its phase is not accurate to ``eps / 10`` at the
critical crossover).  Whole samples alone cannot check the delay margin:
between two close crossovers the loop can lose and regain stability within
one sample of delay.

API: ``margins(controller, family_or_member, omega=None)`` -> ``MarginReport``
(``.members``: one ``LoopMargins`` per member; ``.worst()`` -> ``{quantity:
(value, member name)}``; ``print(report)``; ``report.plot()``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._tolerances import NYQUIST_RTOL
from ..controller import DiscreteController
from ._response import SisoResponse
from .convert import fractional_delay, series
from .family import INPUTS, OUTPUTS, FamilyMember, PlantFamily

__all__ = ["margins", "loop_margins", "LoopMargins", "MarginReport", "Crossing",
           "frequency_grid"]

#: A gain crossing found by root finding is on the negative real axis when
#: ``|Im L| <=`` this times ``|L|``.
CROSSING_RTOL = 1e-8
#: ``L`` at ``z = -1`` (real there) counts as real when ``|Im L| <=`` this times ``|L|``.
NYQUIST_REAL_RTOL = 1e-9

#: Relative gain step of the closed-loop cross-check.
CHECK_EPS = 1e-3
#: Points inside every bracket per round of the batched refinement.
ZOOM_POINTS = 15
#: Rounds of root refinement: brackets shrink to 16^-5 of the grid spacing.
ROOT_ROUNDS = 5
#: Rounds of peak refinement: brackets shrink to 8^-6 of twice the grid spacing.
PEAK_ROUNDS = 6


@dataclass(frozen=True)
class Crossing:
    """One crossing of the loop's frequency response.

    ``omega`` in rad/s.  For a real-axis crossing ``value`` is the gain
    factor ``k = -1 / L(omega)`` that puts it on -1 (``k > 0``: negative real
    axis); for a crossover (``|L| = 1``) it is the phase margin in degrees.

    Examples
    --------
    >>> Crossing(1271.2, 4.81).value
    4.81
    """

    omega: float
    value: float


@dataclass(frozen=True, eq=False)
class LoopMargins:
    """Margins of one loop ``L = C G z^-d`` (module docstring for the definitions).

    Attributes
    ----------
    name : str
        The family member's name.
    stable : bool
        All closed-loop poles strictly inside the unit circle at k = 1.
    radius : float
        Largest closed-loop pole modulus at k = 1.
    gain_crossings : tuple of Crossing
        Every crossing of the negative real axis (value = k).
    gm_upper, gm_lower : float
        Stable gain range (lower, upper) around 1; NaN when unstable at k = 1.
    gm_upper_omega, gm_lower_omega : float
        Where they occur (NaN if none).
    crossovers : tuple of Crossing
        Every gain crossover (value = phase margin in deg, in (-180, 180]).
    pm, pm_omega : float
        Smallest |phase margin| (deg) and its crossover.
    dm, dm_samples, dm_omega : float
        Delay margin (s), in samples of h, and the crossover that sets it.
    disk_alpha, disk_omega : float
        Symmetric disk margin and the frequency of the peak of |S - 1/2|.
    ms, ms_omega, mt, mt_omega : float
        Peaks of |S| and |T| and where.
    checks : dict
        Closed-loop pole cross-checks: ``{"gm_upper": bool, "gm_lower": bool,
        "delay": bool}`` (True: a pole crosses the unit circle where claimed;
        missing when the margin is 0/inf).
    omega, L : ndarray
        The refined grid and the loop response on it (for plots).
    model, segment : str, int
        The member's model (``"M2:1"``) and gear segment (0 = k1_low).

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> lm = loop_margins(reference_pid(), PlantFamily.from_benchmark(sets=("nom",))[-1])
    >>> round(lm.pm, 1), round(lm.dm_samples, 2), [round(g.value, 3) for g in lm.gain_crossings]
    (14.6, 6.87, [0.214, 4.767])
    """

    name: str
    h: float
    delay: int
    stable: bool
    radius: float
    gain_crossings: tuple
    gm_upper: float
    gm_upper_omega: float
    gm_lower: float
    gm_lower_omega: float
    crossovers: tuple
    pm: float
    pm_omega: float
    dm: float
    dm_samples: float
    dm_omega: float
    disk_alpha: float
    disk_omega: float
    ms: float
    ms_omega: float
    mt: float
    mt_omega: float
    checks: dict = field(default_factory=dict)
    omega: np.ndarray = field(default=None, repr=False)
    L: np.ndarray = field(default=None, repr=False)
    model: str = ""
    segment: int = -1

    @property
    def disk_gain_range(self) -> tuple[float, float]:
        """Simultaneous gain range ``[(2-a)/(2+a), (2+a)/(2-a)]`` of the disk margin.

        Examples
        --------
        >>> from robustdesign import reference_pid
        >>> lm = loop_margins(reference_pid(), PlantFamily.from_benchmark(sets=("nom",))[0])
        >>> [round(g, 3) for g in lm.disk_gain_range]
        [0.641, 1.561]
        """
        a = self.disk_alpha
        if a >= 2:
            return 0.0, math.inf
        return (2 - a) / (2 + a), (2 + a) / (2 - a)

    @property
    def disk_phase(self) -> float:
        """Simultaneous phase margin ``2 atan(alpha/2)`` of the disk margin (deg).

        Examples
        --------
        >>> from robustdesign import reference_pid
        >>> lm = loop_margins(reference_pid(), PlantFamily.from_benchmark(sets=("nom",))[0])
        >>> round(lm.disk_phase, 2)
        24.71
        """
        return math.degrees(2 * math.atan(self.disk_alpha / 2))

    @property
    def verified(self) -> bool:
        """True when every closed-loop cross-check passed.

        Examples
        --------
        >>> from robustdesign import reference_pid
        >>> lm = loop_margins(reference_pid(), PlantFamily.from_benchmark(sets=("nom",))[0])
        >>> lm.verified, sorted(lm.checks)
        (True, ['delay', 'gm_lower', 'gm_upper'])
        """
        return all(self.checks.values())

    def row(self) -> str:
        """One table row (see :meth:`MarginReport.table`).

        Examples
        --------
        >>> from robustdesign import reference_pid
        >>> lm = loop_margins(reference_pid(), PlantFamily.from_benchmark(sets=("nom",))[0])
        >>> lm.row().split()[:6]
        ['nom', '/', 'k1=16.7', 'yes', '-11.31', '13.65']
        """
        lo, hi = (_db(k) for k in (self.gm_lower, self.gm_upper))
        return (f"{self.name:<18} {'yes' if self.stable else 'NO':>6} {lo:>7} {hi:>7} "
                f"{self.pm:7.2f} {1e3 * self.dm:7.3f} {self.dm_samples:7.2f} "
                f"{self.disk_alpha:6.3f} {self.disk_phase:6.2f} {self.ms:6.3f} "
                f"{self.mt:6.3f} {'yes' if self.verified else 'NO':>8}")


def _db(k: float) -> str:
    """A gain factor in dB as text (``-inf`` for 0, ``nan`` for NaN)."""
    if math.isnan(k):
        return "nan"
    return "-inf" if k == 0 else ("inf" if math.isinf(k) else f"{20 * math.log10(k):.2f}")


#: The worst-case line: quantity -> (label, unit, conversion from the stored value).
_WORST_UNITS = {"gm_upper": ("GMup", "dB", _db), "gm_lower": ("GMlo", "dB", _db),
                "pm": ("PM", "deg", lambda v: f"{v:.2f}"),
                "dm": ("DM", "ms", lambda v: f"{1e3 * v:.3f}"),
                "disk_alpha": ("disk a", "", lambda v: f"{v:.3f}"),
                "ms": ("Ms", "", lambda v: f"{v:.3f}"), "mt": ("Mt", "", lambda v: f"{v:.3f}"),
                "radius": ("radius", "", lambda v: f"{v:.6f}")}

_HEADER = (f"{'member':<18} {'stable':>6} {'GMlo dB':>7} {'GMup dB':>7} {'PM deg':>7} "
           f"{'DM ms':>7} {'DM smp':>7} {'disk a':>6} {'dk deg':>6} {'Ms':>6} {'Mt':>6} "
           f"{'verified':>8}")

#: quantity -> (attribute, True if larger is worse)
_WORST = {"gm_upper": ("gm_upper", False), "gm_lower": ("gm_lower", True),
          "pm": ("pm", False), "dm": ("dm", False), "disk_alpha": ("disk_alpha", False),
          "ms": ("ms", True), "mt": ("mt", True), "radius": ("radius", True)}


@dataclass(frozen=True, eq=False)
class MarginReport:
    """Margins of one controller over a family: a table and a plot.

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> rep = margins(reference_pid(), PlantFamily.from_benchmark(sets=("nom",)).k1_extremes())
    >>> len(rep.members), rep.all_stable
    (2, True)
    >>> value, who = rep.worst()["gm_upper"]
    >>> round(20 * math.log10(value), 1), who
    (13.6, 'nom / k1=100')
    """

    controller: str
    members: tuple

    @property
    def all_stable(self) -> bool:
        """Every member's closed loop is stable.

        Examples
        --------
        >>> from robustdesign import reference_pid
        >>> margins(reference_pid(), PlantFamily.from_benchmark(sets=("nom",))[0]).all_stable
        True
        """
        return all(m.stable for m in self.members)

    def __getitem__(self, key) -> LoopMargins:
        """A member's margins by name, or by ``(model, segment)`` (segment 0 = k1_low).

        Examples
        --------
        >>> from robustdesign import reference_pid
        >>> rep = margins(reference_pid(), PlantFamily.from_benchmark(sets=("nom",)))
        >>> rep["nom", -1].name, rep["nom / k1=16.7"].segment
        ('nom / k1=100', 0)
        >>> rep["nom / k1=16.70"]
        Traceback (most recent call last):
        ...
        KeyError: "no member 'nom / k1=16.70'; did you mean 'nom / k1=16.7'? Members: 'nom / k1=16.7', 'nom / k1=37.52', 'nom / k1=58.35', 'nom / k1=79.17', 'nom / k1=100' (or select by (model, segment), e.g. ('nom', 0))"
        """
        from .family import find_member

        return find_member(self.members, key)

    def worst(self) -> dict[str, tuple[float, str]]:
        """Worst value of each quantity over the family and the member attaining it.

        Examples
        --------
        >>> from robustdesign import reference_pid
        >>> rep = margins(reference_pid(), PlantFamily.from_benchmark(sets=("nom",)))
        >>> sorted(rep.worst())[:3]
        ['disk_alpha', 'dm', 'gm_lower']
        """
        out = {}
        for key, (attr, larger_worse) in _WORST.items():
            sign = 1.0 if larger_worse else -1.0
            # NaN (an unstable loop has no gain margins) counts as the worst
            out[key] = max(((getattr(m, attr), m.name) for m in self.members),
                           key=lambda vn: math.inf if math.isnan(vn[0]) else sign * vn[0])
        return out

    def weakest(self, n: int = 4) -> list[LoopMargins]:
        """The ``n`` members with the smallest disk margin (unstable ones first).

        Examples
        --------
        >>> from robustdesign import reference_pid
        >>> rep = margins(reference_pid(), PlantFamily.from_benchmark(sets=("nom",)))
        >>> [m.name for m in rep.weakest(2)]
        ['nom / k1=58.35', 'nom / k1=37.52']
        """
        ranked = sorted(self.members, key=lambda m: (m.stable, m.disk_alpha))
        return ranked[:n]

    def table(self) -> str:
        """The report as text: one row per member, then the worst case.

        Examples
        --------
        >>> from robustdesign import reference_pid
        >>> rep = margins(reference_pid(), PlantFamily.from_benchmark(sets=("nom",))[0])
        >>> rep.table().splitlines()[1].split()[:4]
        ['member', 'stable', 'GMlo', 'dB']
        """
        n = len(self.members)
        lines = [f"margins of {self.controller!r} (L = C G z^-d, {n} loop{'s' if n != 1 else ''})",
                 _HEADER, "-" * len(_HEADER)]
        lines += [m.row() for m in self.members]
        lines.append("-" * len(_HEADER))
        lines.append("worst over the family (units as above; the member attaining each):")
        for key, (value, who) in self.worst().items():
            label, unit, fmt = _WORST_UNITS[key]
            lines.append(f"  {label + (' ' + unit if unit else ''):<10} {fmt(value):>9}   {who}")
        lines.append("radius: the largest modulus of the closed-loop poles (stable when "
                     "below 1); disk a: the symmetric disk margin alpha; verified: the "
                     "margins agree with closed-loop poles of the loop moved by them")
        return "\n".join(lines)

    __str__ = table

    def plot(self, kind: str = "bode", members=None, fig=None):
        """Bode or Nichols chart with the margins marked (``plotting.analysis``).

        Parameters
        ----------
        kind : {"bode", "nichols"}
        members : str, tuple or list, optional
            Member names or ``(model, segment)`` keys to draw (default: the
            few with the smallest disk margin, see :meth:`weakest`).
        fig : matplotlib Figure, optional

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> from robustdesign import reference_pid
        >>> rep = margins(reference_pid(), PlantFamily.from_benchmark(sets=("nom",))[0])
        >>> len(rep.plot().axes)
        2
        """
        from ..plotting.analysis import plot_margins

        return plot_margins(self, kind=kind, members=members, fig=fig)


# -- frequency grid ----------------------------------------------------------------
def frequency_grid(h: float, poles=(), omega_min: float = 1e-3, n: int = 3000) -> np.ndarray:
    """Log grid up to ``pi/h`` (included), densified near lightly damped poles.

    Parameters
    ----------
    h : float
        Sample time (s).
    poles : array_like
        Discrete poles (or zeros); each with ``0.5 < |z| < 1`` and
        ``0 < arg z < pi`` adds 81 points over +-10 half-bandwidths of its
        peak (or dip).
    omega_min : float
        Lowest frequency (rad/s).
    n : int
        Points of the log grid.

    Examples
    --------
    >>> w = frequency_grid(0.0005, n=100)
    >>> w.size, bool(w[-1] == np.pi / 0.0005)
    (100, True)
    """
    top = math.pi / h
    parts = [np.logspace(math.log10(omega_min), math.log10(top), n)]
    for p in np.atleast_1d(np.asarray(poles, dtype=complex)):
        r, th = abs(p), np.angle(p)
        if 0.5 < r < 1 and 0 < th < math.pi:
            w0, beta = th / h, -math.log(r) / h
            local = w0 + beta * np.linspace(-10, 10, 81)
            parts.append(local[(local > omega_min) & (local < top)])
    w = np.unique(np.concatenate(parts))
    w[-1] = top
    return w


# -- the computation ------------------------------------------------------------------
def _loop_function(ctrl: DiscreteController, member: FamilyMember):
    """``omega -> L(e^{j omega h})`` (vectorized, exact to rounding: :class:`SisoResponse`)."""
    c = SisoResponse(ctrl.A, ctrl.B, ctrl.C, ctrl.D)
    g = member._siso(True, OUTPUTS.index("y"), INPUTS.index("u"))

    def L(omega):
        z = np.exp(1j * np.atleast_1d(np.asarray(omega, dtype=float)) * member.h)
        return c(z) * g(z)
    return L


def _brackets(omega, values):
    """Grid intervals ``(lo, hi)`` over which ``values`` changes sign, and exact grid zeros."""
    s = np.sign(values)
    i = np.nonzero(s[:-1] * s[1:] < 0)[0]
    return omega[i], omega[i + 1], [float(w) for w in omega[values == 0]]


def _zoom_points(lo, hi) -> np.ndarray:
    """``ZOOM_POINTS + 2`` equally spaced points on every bracket (ends included), flat."""
    t = np.linspace(0.0, 1.0, ZOOM_POINTS + 2)
    return (lo[:, None] + (hi - lo)[:, None] * t).ravel()


def _refine_roots(L, phis, omega, Lw) -> list[list[float]]:
    """Roots of the real functions ``phi(L(w))`` in ``phis``, all refined together.

    Every sign change of ``phi(L)`` on the grid is a bracket.  Each round
    evaluates ``L`` once, on ``ZOOM_POINTS`` points inside every bracket of
    every function, and keeps the first sub-interval that still changes
    sign, so a bracket shrinks by ``ZOOM_POINTS + 1`` per round; after
    ``ROOT_ROUNDS`` rounds the root is placed by linear interpolation
    (regula falsi) in what is left, a bracket ``16^-5`` times the grid
    spacing, where the interpolation error is second order in that width.
    """
    found, los, his, owner = [], [], [], []
    for k, phi in enumerate(phis):
        lo, hi, exact = _brackets(omega, phi(Lw))
        found.append(exact)
        los.append(lo)
        his.append(hi)
        owner.append(np.full(lo.size, k))
    lo, hi, owner = np.concatenate(los), np.concatenate(his), np.concatenate(owner)
    n = ZOOM_POINTS + 2
    for _ in range(ROOT_ROUNDS if lo.size else 0):
        w = _zoom_points(lo, hi).reshape(lo.size, n)
        v = L(w.ravel()).reshape(lo.size, n)
        for b in range(lo.size):
            f = phis[owner[b]](v[b])
            change = np.nonzero(np.sign(f[:-1]) * np.sign(f[1:]) <= 0)[0]
            if change.size:
                lo[b], hi[b] = w[b, change[0]], w[b, change[0] + 1]
    if lo.size:
        ends = L(np.concatenate([lo, hi])).reshape(2, lo.size)
        for b in range(lo.size):
            phi = phis[owner[b]]
            flo, fhi = float(phi(ends[0, b:b + 1])[0]), float(phi(ends[1, b:b + 1])[0])
            if flo == 0 or flo == fhi:
                found[owner[b]].append(float(lo[b]))
            elif fhi == 0:
                found[owner[b]].append(float(hi[b]))
            else:
                found[owner[b]].append(float(lo[b] - flo * (hi[b] - lo[b]) / (fhi - flo)))
    return [sorted(f) for f in found]


def _refine_peaks(L, phis, omega, Lw) -> list[tuple[float, float]]:
    """``(max, argmax)`` of each ``phi(L(w))`` in ``phis``, refined together.

    The grid maximum's two neighbours bracket the peak.  Each round
    evaluates ``L`` once on ``ZOOM_POINTS`` points inside every bracket and
    keeps the best point's two neighbours, shrinking the bracket by
    ``(ZOOM_POINTS + 1) / 2`` per round for ``PEAK_ROUNDS`` rounds.  The
    best value seen is returned; it is never below the grid maximum.
    """
    best = []
    lo, hi = np.empty(len(phis)), np.empty(len(phis))
    for k, phi in enumerate(phis):
        values = phi(Lw)
        i = int(np.argmax(values))
        best.append((float(values[i]), float(omega[i])))
        lo[k], hi[k] = omega[max(i - 1, 0)], omega[min(i + 1, omega.size - 1)]
    n = ZOOM_POINTS + 2
    for _ in range(PEAK_ROUNDS):
        w = _zoom_points(lo, hi).reshape(len(phis), n)
        v = L(w.ravel()).reshape(len(phis), n)
        for k, phi in enumerate(phis):
            f = phi(v[k])
            j = int(np.argmax(f))
            if f[j] > best[k][0]:
                best[k] = (float(f[j]), float(w[k, j]))
            lo[k], hi[k] = w[k, max(j - 1, 0)], w[k, min(j + 1, n - 1)]
    return best


def _sin_phase(v):
    return v.imag / np.abs(v)


def _log_gain(v):
    return np.log(np.abs(v))


def _gain_crossings(L, omega, roots) -> tuple:
    """Crossings of the negative real axis, k = -1/L > 0 (module docstring)."""
    found = []
    if roots:
        for w, v in zip(roots, L(np.asarray(roots))):
            if v.real < 0 and abs(v.imag) <= CROSSING_RTOL * abs(v):
                found.append(Crossing(float(w), float(-1 / v.real)))
    top = L(omega[-1])[0]                            # z = -1: L is real there
    if top.real < 0 and abs(top.imag) <= NYQUIST_REAL_RTOL * abs(top):
        found.append(Crossing(float(omega[-1]), float(-1 / top.real)))
    return tuple(found)


def _crossovers(L, roots) -> tuple:
    found = []
    for w, v in zip(roots, L(np.asarray(roots)) if roots else ()):
        pm = 180.0 + math.degrees(np.angle(v))
        pm = (pm + 180.0) % 360.0 - 180.0
        found.append(Crossing(float(w), 180.0 if pm == -180.0 else float(pm)))
    return tuple(found)


def _radius(member, ctrl, gain=1.0, delay=None) -> float:
    return float(np.abs(member.closed_loop_poles(ctrl, gain, delay)).max())


def _delay_check_possible(dm_samples: float, omega: float, h: float, eps: float) -> bool:
    """True when the Thiran filter reproduces the delay's phase at ``omega`` to eps/10."""
    for D in (dm_samples * (1 - eps), dm_samples * (1 + eps)):
        g = fractional_delay(D, h).freqresp([omega])[0]
        err = abs(np.angle(g * np.exp(1j * omega * D * h)))
        if not err < 0.1 * eps * omega * D * h:
            return False
    return True


def _checks(member, ctrl, up, lo, dm_samples, dm_omega) -> dict:
    """Closed-loop pole cross-checks of the margins (module docstring)."""
    out = {}
    e = CHECK_EPS
    if np.isfinite(up):
        out["gm_upper"] = (_radius(member, ctrl, up * (1 - e)) < 1
                           < _radius(member, ctrl, up * (1 + e)))
    if np.isfinite(lo) and lo > 0:
        out["gm_lower"] = (_radius(member, ctrl, lo * (1 + e)) < 1
                           < _radius(member, ctrl, lo * (1 - e)))
    if 0 < dm_samples < 200 and _delay_check_possible(dm_samples, dm_omega, member.h, e):
        def delayed(D):
            return series(fractional_delay(D, member.h), ctrl)
        out["delay"] = (_radius(member, delayed(dm_samples * (1 - e))) < 1
                        < _radius(member, delayed(dm_samples * (1 + e))))
    return out


def _resonant_points(ctrl, member) -> np.ndarray:
    """Discrete poles and zeros of plant and controller, where L's phase moves fast."""
    from .convert import zeros

    plant_zeros = np.exp(np.concatenate([member.antiresonance_zeros()]) * member.h)
    return np.concatenate([np.linalg.eigvals(member.matrices()[0]), plant_zeros, ctrl.poles(),
                           zeros(ctrl) if ctrl.order else np.zeros(0)])


def loop_margins(ctrl: DiscreteController, member: FamilyMember, omega=None,
                 check: bool = True) -> LoopMargins:
    """Margins of the loop ``L = C G z^-d`` of one family member.

    Parameters
    ----------
    ctrl : DiscreteController
        ``u = C(z) e``, ``e = -y``.
    member : FamilyMember
    omega : array_like, optional
        The base grid (rad/s, up to ``pi/h``); default :func:`frequency_grid`
        with the poles and zeros of plant and controller.
    check : bool
        Run the closed-loop pole cross-checks.

    Returns
    -------
    LoopMargins

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> m = PlantFamily.from_benchmark(sets=("nom",))[0]
    >>> lm = loop_margins(reference_pid(), m)
    >>> lm.stable, round(lm.gm_lower, 3), round(lm.gm_upper, 3), lm.verified
    (True, 0.272, 4.814, True)
    """
    if not isinstance(ctrl, DiscreteController):
        raise TypeError(f"margins need a DiscreteController, got {type(ctrl).__name__}")
    if not isinstance(member, FamilyMember):
        raise TypeError(f"margins need a FamilyMember, got {type(member).__name__}")
    ctrl.check_sample_time(member.h)
    L = _loop_function(ctrl, member)
    if omega is None:
        omega = frequency_grid(member.h, _resonant_points(ctrl, member))
    omega = np.asarray(omega, dtype=float)
    if omega.ndim != 1 or omega.size < 2 or np.any(np.diff(omega) <= 0) or omega[0] <= 0:
        raise ValueError("omega must be an increasing 1-D grid of positive frequencies")
    if omega[-1] > math.pi / member.h * (1 + NYQUIST_RTOL):
        raise ValueError(f"omega must stay below the Nyquist frequency pi/h = "
                         f"{math.pi / member.h:g} rad/s")
    Lw = L(omega)
    if not np.all(np.isfinite(Lw)) or np.any(Lw == 0):
        raise ValueError("the loop has a pole or zero on the grid (on the unit circle); "
                         "shift the grid")
    radius = _radius(member, ctrl)
    stable = radius < 1.0
    phase_roots, gain_roots = _refine_roots(L, (_sin_phase, _log_gain), omega, Lw)
    gains = _gain_crossings(L, omega, phase_roots)
    ks = np.array([g.value for g in gains])
    up_i = [i for i, k in enumerate(ks) if k > 1]
    lo_i = [i for i, k in enumerate(ks) if k < 1]
    up = min(ks[up_i]) if up_i else math.inf
    lo = max(ks[lo_i]) if lo_i else 0.0
    up_w = gains[up_i[int(np.argmin(ks[up_i]))]].omega if up_i else math.nan
    lo_w = gains[lo_i[int(np.argmax(ks[lo_i]))]].omega if lo_i else math.nan
    xo = _crossovers(L, gain_roots)
    if xo:
        j = int(np.argmin([abs(c.value) for c in xo]))
        pm, pm_w = abs(xo[j].value), xo[j].omega
        taus = [math.radians(c.value % 360.0) / c.omega for c in xo]
        k = int(np.argmin(taus))
        dm, dm_w = taus[k], xo[k].omega
    else:
        pm, pm_w, dm, dm_w = math.inf, math.nan, math.inf, math.nan
    (ms, ms_w), (mt, mt_w), (peak, disk_w) = _refine_peaks(
        L, (lambda v: np.abs(1 / (1 + v)), lambda v: np.abs(v / (1 + v)),
            lambda v: np.abs(1 / (1 + v) - 0.5)), omega, Lw)
    alpha = 1 / peak
    if not stable:
        up = lo = math.nan
        pm = dm = alpha = 0.0
    dm_samples = dm / member.h
    checks = _checks(member, ctrl, up, lo, dm_samples, dm_w) if (check and stable) else {}
    return LoopMargins(member.name, member.h, member.delay, bool(stable), radius, gains,
                       float(up), float(up_w), float(lo), float(lo_w), xo, float(pm),
                       float(pm_w), float(dm), float(dm_samples), float(dm_w), float(alpha),
                       float(disk_w), ms, ms_w, mt, mt_w, checks, omega, Lw,
                       member.model, member.segment)


def margins(ctrl: DiscreteController, family, omega=None, check: bool = True,
            delay: int | None = None) -> MarginReport:
    """Margins of ``ctrl`` on every member of ``family`` (a family, a member, or a plant).

    Parameters
    ----------
    ctrl : DiscreteController
    family : PlantFamily, FamilyMember, python-control model, (A, B, C, D) or list
        A plant that is not a family or member is made one by
        :func:`robustdesign.analysis.models.as_family`: a continuous model
        sampled by ZOH at ``ctrl.dt``, a discrete one at ``ctrl.dt`` used as
        given, each with ``delay`` samples of measurement delay.
    omega : array_like, optional
        Base grid passed to :func:`loop_margins`.
    check : bool
        Run the closed-loop pole cross-checks.
    delay : int, optional
        Measurement delay (samples) of a plant given as a model (default 0);
        members and families keep their own.

    Returns
    -------
    MarginReport

    Raises
    ------
    PlantError
        A plant that cannot be used, with what to pass instead.

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> fam = PlantFamily.from_benchmark(sets=("nom",))
    >>> rep = margins(reference_pid(), fam[-1])
    >>> print(rep.table().splitlines()[0])
    margins of 'reference PID' (L = C G z^-d, 1 loop)
    """
    if not isinstance(family, (FamilyMember, PlantFamily)):
        from .models import as_family

        family = as_family(family, ctrl.dt, delay)
    elif delay is not None:
        raise ValueError("delay= applies to a plant given as a model; a family or member "
                         "keeps its own delay")
    members = [family] if isinstance(family, FamilyMember) else list(family)
    if not members:
        raise ValueError("the family is empty")
    return MarginReport(ctrl.name, tuple(loop_margins(ctrl, m, omega, check) for m in members))
