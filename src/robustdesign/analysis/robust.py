"""Worst-case linear robust stability of a sampled loop over an uncertainty box.

The analogue of MATLAB's ``robstab`` / ``wcdiskmargin`` for the benchmark's
loop: a :class:`~robustdesign.controller.DiscreteController` closing the
sampled plant (ZOH at h, the measurement delay of d samples as states,
``robustdesign.sampled``) at every gear slope of every model of an
:class:`~robustdesign.analysis.uncertainty.UncertaintyBox` (the segment
slopes of the definition, scaled by the point's ``k1`` factor).

Destabilizing (upper) bounds: a global search
    1. the nominal point, every corner (when ``2^n <= max_corners``) and a
       seeded space-filling sample (Sobol' by default);
    2. the closed-loop spectral radius of every point at every slope
       (eigenvalues of the closed-loop matrix), and on a frequency grid the
       symmetric disk margin, the gain margins and the delay margin;
    3. local optimization (L-BFGS-B with bounds on the normalized
       coordinates, finite-difference gradients) from the ``starts`` worst
       points of each quantity;
    4. each worst point confirmed: its radius by the eigenvalues of
       :meth:`FamilyMember.closed_loop_poles` (an independent path through
       ``Plant.linear`` and ``FamilyMember``), its margins by
       :func:`robustdesign.analysis.margins.loop_margins` (refined grid,
       closed-loop pole cross-checks).
    Any point found is a genuine model of the box, so a found instability
    is certain; a search that finds none proves nothing.

Robust stability margin (robstab's sense): the largest ``k`` such that the
box scaled by ``k`` about its nominal (normalized coordinates in
``[-k, k]``) holds only stable loops.  Upper bound: the smallest ``k`` of a
destabilizing point found: bisection along the rays from the nominal to the
most unstable points found, then a new search inside the smaller box,
repeated while it finds a smaller one.  Lower bound: the
largest ``k`` certified by :mod:`robustdesign.analysis.box_certificate`
(zero exclusion, a proof under the assumptions stated there), found by
bisection.  The critical
frequency is the angle of the critical closed-loop pole over ``h``.
"""
from __future__ import annotations

import math
import os
import threading
import time
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from .._tolerances import FACTOR_TOL, SCALE_INSET, TIE_BREAK
from ..controller import DiscreteController
from . import _box_loops as bl
from ._response import SisoResponse
from .uncertainty import UncertaintyBox, UncertaintyError, off_nominal

__all__ = ["WorstCase", "RobustStability", "RadiusMap", "BoxLoop", "robust_stability",
           "certify_result", "QUANTITIES"]

_COUNTING = threading.Lock()
#: A worst radius is confirmed when the member-by-member recomputation agrees with the
#: batched screen to this (absolute; both are moduli of eigenvalues near 1).
CONFIRM_TOL = 1e-9
#: Smallest pole angle (rad) used as a frequency point of the disk margin: keeps
#: ``z = 1`` (an integrator, ``C`` infinite) out.
MIN_ANGLE = 1e-6
#: Threads of a box analysis by default: the screen's chunks, the searches side by side.
THREADS = min(2, os.cpu_count() or 1)

#: Unstable points whose rays from the nominal are bisected in each round of the upper
#: bound's search (the most unstable first; :func:`nearest_ray`).
RAY_CANDIDATES = 256
#: Bisection steps of those rays (a relative precision of 2^-16), and how many of the
#: nearest are then bisected to full precision.
RAY_COARSE, RAY_FINE = 16, 4
#: Rounds of the upper bound's search after the first bisection, at most.
UPPER_ROUNDS = 6

#: Searched quantities -> (description, unit, True if larger is worse).
QUANTITIES = {"radius": ("closed-loop spectral radius", "", True),
              "disk": ("symmetric disk margin alpha", "", False),
              "gain_upper": ("upper gain margin", "x", False),
              "gain_lower": ("lower gain margin", "x", True),
              "delay": ("delay margin", "ms", False)}


class BoxLoop:
    """The loop of one controller over one box, evaluated in batches.

    Parameters
    ----------
    ctrl : DiscreteController
    box : UncertaintyBox
    delay : int, optional
        Measurement delay in samples (default: the benchmark's).
    n_omega : int
        Points of the log frequency grid (1 rad/s to ``pi/h``) of the margins.
    chunk : int
        Points per batch of the eigenvalue and frequency-response arrays.
    threads : int, optional
        Threads computing the batches (default: 2 or the cores if fewer);
        the results do not depend on it.

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> from robustdesign.analysis.uncertainty import UncertaintyBox
    >>> loop = BoxLoop(reference_pid(), UncertaintyBox.from_benchmark(set="M1"))
    >>> r, _ = loop.radii(np.zeros((1, 12)))
    >>> r.shape, bool(r.max() < 1)
    ((1, 5), True)
    """

    def __init__(self, ctrl: DiscreteController, box: UncertaintyBox, delay: int | None = None,
                 n_omega: int = 300, chunk: int = 256, threads: int | None = None):
        if not isinstance(ctrl, DiscreteController):
            raise TypeError(f"robust stability needs a DiscreteController, got "
                            f"{type(ctrl).__name__}")
        ctrl.check_sample_time(box.bench.h)
        self.ctrl, self.box, self.bench = ctrl, box, box.bench
        self.h = box.bench.h
        self.delay = box.bench.control.delay_samples if delay is None else int(delay)
        self.slopes = np.asarray(box.bench.gear.slopes, dtype=float)
        self.structure = bl.LoopStructure(ctrl, 8, 1.0, self.delay)
        self.omega = np.logspace(0, math.log10(math.pi / self.h), n_omega)
        self.zgrid = np.exp(1j * self.omega * self.h)
        self.ctrl_resp = ctrl.freqresp(self.omega)
        self.ctrl_siso = SisoResponse(ctrl.A, ctrl.B, ctrl.C, ctrl.D)
        self.cz = np.ascontiguousarray(self.ctrl_resp * self.zgrid ** (-self.delay))
        self.chunk = chunk
        self.threads = THREADS if threads is None else max(1, int(threads))
        self.evaluations = 0

    def _sampled(self, points, modal: bool = False, segment: int | None = None):
        F = self.box.factor_array(np.atleast_2d(points))
        slopes = self.slopes if segment is None else self.slopes[[segment]]
        A, B = bl.continuous_stack(self.bench, F, slopes)
        return bl.zoh_stack(A, B, self.h, modal)

    def _count(self, n: int) -> None:
        with _COUNTING:              # searches on two threads share the counter
            self.evaluations += n

    def _chunks(self, fn, pts) -> list:
        """``fn`` of each run of ``chunk`` consecutive points, in order, on the loop's threads.

        The chunks do not depend on the number of threads, and each is
        computed alike wherever it runs: the same numbers bit for bit.
        """
        return bl.thread_map(fn, [pts[i:i + self.chunk] for i in range(0, len(pts), self.chunk)],
                             self.threads)

    def radii(self, points, segment: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Spectral radius ``(P, S)`` and critical pole of each point at each slope.

        With ``segment``, that gear segment only (shape ``(P, 1)``).
        """
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        shape = (len(pts), self.slopes.size if segment is None else 1)

        def one(part):
            Ad, Bd = self._sampled(part, segment=segment)
            return bl.radii(self.structure.matrices(Ad, Bd))

        parts = self._chunks(one, pts)
        self._count(len(pts))
        if not parts:
            return np.empty(shape), np.empty(shape, dtype=complex)
        return (np.concatenate([r for r, _ in parts]),
                np.concatenate([c for _, c in parts]))

    def margins(self, points, segment: int | None = None) -> dict[str, np.ndarray]:
        """Grid margins ``(P, S)`` per quantity (NaN where the loop is unstable).

        ``"radius"`` is the spectral radius, the same numbers as :meth:`radii`.
        """
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        shape = (len(pts), self.slopes.size if segment is None else 1)

        def one(part):
            Ad, Bd, poles, res = self._sampled(part, modal=True, segment=segment)
            ev = np.linalg.eigvals(self.structure.matrices(Ad, Bd))
            r = np.abs(ev).max(axis=-1)
            g = self._grid_margins(poles, res)
            g["disk"] = np.minimum(g["disk"], self._disk_at_poles(ev, poles, res))
            out = {"radius": r}
            for q in ("disk", "gain_upper", "gain_lower", "delay"):
                out[q] = np.where(r < 1, g[q], np.nan)
            return out

        parts = self._chunks(one, pts)
        self._count(len(pts))
        if not parts:
            return {q: np.empty(shape) for q in QUANTITIES}
        return {q: np.concatenate([p[q] for p in parts]) for q in QUANTITIES}

    def _grid_margins(self, poles, res) -> dict[str, np.ndarray]:
        """:func:`grid_margins` of the loops with plant partial fractions ``(poles, res)``
        (stacked ``(..., 8)``), computed without forming their responses on the grid."""
        from ._margins_kernel import grid_margins_from_fractions  # numba, on first use

        shape = poles.shape[:-1]
        flat = [np.ascontiguousarray(a.reshape(-1, a.shape[-1]), dtype=complex)
                for a in (poles, res)]
        out = grid_margins_from_fractions(*flat, self.cz, self.zgrid, self.omega)
        return {q: v.reshape(shape) for q, v in zip(("disk", "gain_upper", "gain_lower",
                                                     "delay"), out)}

    def _disk_at_poles(self, ev, poles, res, n: int = 8) -> np.ndarray:
        """Disk margin from ``|S - 1/2|`` at the angles of the slowest-decaying poles.

        A lightly damped closed-loop pole puts a peak of ``|S|`` narrower than
        the log grid's spacing at its angle; evaluating there catches it.
        """
        from ._margins_kernel import disk_at_points  # numba, on first use

        upper = np.where(ev.imag > 0, np.abs(ev), 0.0)
        idx = np.argsort(-upper, axis=-1)[..., :n]
        th = np.clip(np.angle(np.take_along_axis(ev, idx, axis=-1)), MIN_ANGLE, math.pi)
        z = np.exp(1j * th).reshape(-1, th.shape[-1])                    # (loops, n)
        cz = (self.ctrl_siso(z.ravel()) * z.ravel() ** (-self.delay)).reshape(z.shape)
        flat = [np.ascontiguousarray(a.reshape(-1, a.shape[-1]), dtype=complex)
                for a in (poles, res)]
        return disk_at_points(*flat, z, cz).reshape(th.shape[:-1])


def grid_margins(L: np.ndarray, omega: np.ndarray) -> dict[str, np.ndarray]:
    """Disk, gain and delay margins of loop responses ``L (..., F)`` on a grid.

    The definitions of :mod:`robustdesign.analysis.margins`, with crossings
    found by linear interpolation between grid points (a fast screen; the
    worst points are recomputed exactly by ``loop_margins``).
    """
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        disk = 1.0 / np.abs(1.0 / (1.0 + L) - 0.5).max(axis=-1)
        im, re = L.imag, L.real
        ch = (im[..., :-1] * im[..., 1:]) < 0
        frac = im[..., :-1] / (im[..., :-1] - im[..., 1:])
        rex = re[..., :-1] + frac * (re[..., 1:] - re[..., :-1])
        k = np.where(ch & (rex < 0), -1.0 / rex, np.nan)
        k_end = np.where(re[..., -1] < 0, -1.0 / re[..., -1], np.nan)
        k = np.concatenate([k, k_end[..., None]], axis=-1)
        up = np.where(k > 1, k, np.inf).min(axis=-1)
        lo = np.where(k < 1, k, 0.0).max(axis=-1)
        lm = np.log(np.abs(L))
        cx = (lm[..., :-1] * lm[..., 1:]) < 0
        fx = lm[..., :-1] / (lm[..., :-1] - lm[..., 1:])
        wx = omega[:-1] * (omega[1:] / omega[:-1]) ** fx
        ph = np.angle(L[..., :-1]) + fx * np.angle(L[..., 1:] / L[..., :-1])
        tau = np.mod(ph + math.pi, 2 * math.pi) / wx
        dm = np.where(cx, tau, np.inf).min(axis=-1)
    return {"disk": disk, "gain_upper": up, "gain_lower": lo, "delay": dm}


@dataclass(frozen=True)
class WorstCase:
    """The worst point found for one quantity.

    Attributes
    ----------
    quantity : str
        A key of :data:`QUANTITIES`.
    value : float
        Its value at the point (radius; disk alpha; gain factor; delay in s),
        recomputed exactly: eigenvalues for the radius, ``loop_margins`` for
        the margins.
    point : ndarray
        Normalized coordinates in the box.
    factors : dict
        All twelve factors of the point.
    segment : int
        The gear segment (0 = softest); ``k1`` its slope in Nm/rad.
    k1 : float
    pole : complex
        The critical closed-loop pole (largest modulus, upper half-plane).
    omega : float
        Critical frequency (rad/s): ``angle(pole) / h`` for the radius, the
        frequency of the margin's crossing or peak otherwise.
    confirmed : bool
        The independent recomputation agrees (radius: to 1e-9; margins: the
        closed-loop pole cross-checks of ``loop_margins`` pass).
    """

    quantity: str
    value: float
    point: np.ndarray = field(repr=False)
    factors: dict
    segment: int
    k1: float
    pole: complex
    omega: float
    confirmed: bool

    def to_dict(self) -> dict:
        """JSON-ready fields."""
        return {"value": _num(self.value), "k1": self.k1, "segment": self.segment,
                "parameters": {k: round(v, 6) for k, v in self.factors.items()},
                "omega": _num(self.omega), "confirmed": self.confirmed}


def _certificate_summary(cert):
    """JSON summary of a certificate (its scale, size, critical frequency, assumptions)."""
    if not cert:
        return None
    out = {"scale": _num(getattr(cert, "scale", None))}
    for key in ("items", "critical_omega"):
        if hasattr(cert, key):
            out[key] = _num(getattr(cert, key))
    if hasattr(cert, "assumptions"):
        out["assumptions"] = list(cert.assumptions)
    return out


def _num(x):
    return None if x is None or not math.isfinite(x) else float(x)


@dataclass(frozen=True, eq=False)
class RadiusMap:
    """Closed-loop spectral radius over two parameters at one gear segment.

    The other parameters sit at the worst point's values.  ``radius`` has
    shape ``(len(y), len(x))``.
    """

    controller: str
    box: str
    x_name: str
    y_name: str
    x: np.ndarray
    y: np.ndarray
    radius: np.ndarray
    segment: int
    worst_x: float
    worst_y: float

    def plot(self, ax=None):
        """Draw it (:func:`robustdesign.plotting.robust.plot_radius_map`)."""
        from ..plotting.robust import plot_radius_map

        return plot_radius_map(self, ax=ax)


@dataclass(frozen=True, eq=False)
class RobustStability:
    """Result of :func:`robust_stability`: worst cases, margin bounds, how found.

    Attributes
    ----------
    controller, box : str
    stable : bool
        False when some point of the box was found unstable (certain); True
        means none was found (not a proof, see ``margin_lower``).
    worst : dict
        Quantity -> :class:`WorstCase` (margins only over the stable points).
    margin_lower, margin_upper : float or None
        Bounds on robstab's stability margin ``k`` (None: not certified /
        no destabilizing point found up to ``searched_scale``).
    critical_omega : float or None
        Frequency (rad/s) of the critical pole at the destabilizing point of
        ``margin_upper`` (or at the worst-radius point when none).
    critical_point, critical_factors, critical_segment, critical_radius
        That destabilizing point (normalized coordinates; its twelve factors,
        rounded to 1e-6), its gear segment and its spectral radius recomputed by
        :meth:`FamilyMember.closed_loop_poles` (at least ``1 - CONFIRM_TOL`` when
        the two paths agree; None when no destabilizing point was found).
    searched_scale : float
        The largest box scale searched for the upper bound.
    evaluations : int
        Points evaluated (each at every gear slope).
    seconds : float
    certificate : object or None
        The :class:`~robustdesign.analysis.box_certificate.BoxCertificate` at
        ``margin_lower`` (None: not computed; False: none found).
    influence : dict
        Parameter -> regression slope of the worst segment's radius on the
        normalized coordinate over the samples (which parameters matter).
    samples : (ndarray, ndarray)
        The searched points (nominal, corners, space-filling samples;
        normalized) and their radii per gear segment, before local refinement.
    """

    controller: str
    box: str
    stable: bool
    worst: dict
    margin_lower: float | None
    margin_upper: float | None
    critical_omega: float | None
    searched_scale: float
    evaluations: int
    seconds: float
    certificate: object = None
    influence: dict = field(default_factory=dict)
    loop: BoxLoop = field(default=None, repr=False)
    samples: tuple = field(default=None, repr=False)
    certificate_check: object = field(default=None, repr=False, compare=False)
    critical_point: np.ndarray | None = field(default=None, repr=False, compare=False)
    critical_segment: int | None = None
    critical_radius: float | None = None
    critical_factors: dict | None = None

    def to_dict(self) -> dict:
        """JSON-ready summary (``"stable"``, ``"worst"``, ``"margin"``, ...)."""
        w = self.worst["radius"]
        return {"set": self.box, "controller": self.controller, "stable": self.stable,
                "worst": {"radius": w.value, "k1": w.k1, "segment": w.segment,
                          "parameters": {k: round(v, 6) for k, v in w.factors.items()},
                          "omega": _num(w.omega)},
                "margin": {"lower": _num(self.margin_lower), "upper": _num(self.margin_upper),
                           "critical_omega": _num(self.critical_omega),
                           "critical_segment": self.critical_segment,
                           "critical_radius": _num(self.critical_radius),
                           "critical_parameters": self.critical_factors,
                           "searched_scale": self.searched_scale,
                           "lower_computed": self.certificate is not None,
                           "proven": self.proven,
                           "certificate": _certificate_summary(self.certificate)},
                "worst_margins": {q: self.worst[q].to_dict() for q in QUANTITIES
                                  if q != "radius" and q in self.worst},
                "evaluations": self.evaluations, "seconds": round(self.seconds, 3)}

    @property
    def proven(self) -> bool:
        """True when the whole box is proven stable (a certified margin of at least 1)."""
        return self.margin_lower is not None and self.margin_lower >= 1

    def verdict(self) -> str:
        """One line: proven over the box, instability found, or neither."""
        if not self.stable:
            return "UNSTABLE inside the box"
        if self.proven:
            return f"proven stable over the {self.box} box (margin >= {self.margin_lower:.4g})"
        if self.margin_lower is not None:
            return (f"no instability found (proven only up to x{self.margin_lower:.4g} "
                    f"of the {self.box} box)")
        return "no instability found (not proven)"

    def table(self) -> str:
        """The worst case per quantity, then the margin bounds."""
        lines = [f"robust stability of {self.controller!r} over box {self.box!r} "
                 f"({self.evaluations} points x every gear slope, {self.seconds:.1f} s)",
                 f"{'quantity':<28} {'worst':>10} {'k1 Nm/rad':>10} {'w rad/s':>9} "
                 f"{'confirmed':>9}  where"]
        for q, (text, unit, _) in QUANTITIES.items():
            if q not in self.worst:
                lines.append(f"{text:<28} {'-':>10}")
                continue
            w = self.worst[q]
            v = 1e3 * w.value if q == "delay" else w.value
            vs = f"{v:.6f}" if q == "radius" else f"{v:.4g}"
            lines.append(f"{text + (' (' + unit + ')' if unit else ''):<28} {vs:>10} "
                         f"{w.k1:10.4g} {w.omega:9.1f} {'yes' if w.confirmed else 'NO':>9}  "
                         f"{off_nominal(w.factors, tol=FACTOR_TOL)}")
        lo = ("not computed" if self.certificate is None
              else "none certified" if self.margin_lower is None else f"{self.margin_lower:.4g}")
        up = (f"none found up to x{self.searched_scale:.3g}" if self.margin_upper is None
              else f"{self.margin_upper:.4g}")
        lines.append(f"verdict: {self.verdict()}")
        lines.append(f"stability margin k (box scaled about nominal): lower {lo}, upper {up}"
                     + (f", critical frequency {self.critical_omega:.1f} rad/s"
                        if self.critical_omega else ""))
        if self.critical_factors is not None:
            note = ("" if self.critical_radius >= 1 - CONFIRM_TOL
                    else " (NOT confirmed: the batched screen put it on the circle)")
            lines.append(f"destabilizing point (x{self.margin_upper:.4g}): gear segment "
                         f"{self.critical_segment}, spectral radius {self.critical_radius:.12f} "
                         f"by its poles{note}, "
                         f"{off_nominal(self.critical_factors, tol=FACTOR_TOL)}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.table()

    def radius_map(self, n: int = 41, names: tuple[str, str] | None = None) -> RadiusMap:
        """Radius over the two most influential parameters at the worst segment."""
        box, w = self.loop.box, self.worst["radius"]
        if names is None:
            order = sorted(self.influence, key=lambda k: -abs(self.influence[k]))
            names = tuple(order[:2]) if len(order) >= 2 else (order[0], order[0])
        ix, iy = box.names.index(names[0]), box.names.index(names[1])
        g = np.linspace(-1, 1, n)
        pts = np.repeat(w.point[None, :], n * n, axis=0)
        X, Y = np.meshgrid(g, g)
        pts[:, ix], pts[:, iy] = X.ravel(), Y.ravel()
        r, _ = self.loop.radii(pts)
        vx, vy = box[names[0]].value(g), box[names[1]].value(g)
        return RadiusMap(self.controller, self.box, names[0], names[1], vx, vy,
                         r[:, w.segment].reshape(n, n), w.segment,
                         w.factors[names[0]], w.factors[names[1]])

    def plot(self, ax=None):
        """The radius map over the two most influential parameters (:meth:`radius_map`)."""
        return self.radius_map().plot(ax=ax)


# -- the search -------------------------------------------------------------------

def _candidates(box: UncertaintyBox, samples: int, seed: int, method: str,
                max_corners: int) -> np.ndarray:
    pts = [np.zeros((1, box.dim))]
    if 2 ** box.dim <= max_corners:
        pts.append(box.corners())
    if samples:
        pts.append(box.sample(samples, seed, method))
    return np.concatenate(pts)


def _screen(loop: BoxLoop, pts, margins: bool):
    """``pts`` and their grid margins (``margins``) or only their radii, as ``{"radius": r}``.

    The radius of :meth:`BoxLoop.margins` is that of :meth:`BoxLoop.radii`.
    """
    return pts, (loop.margins(pts) if margins else {"radius": loop.radii(pts)[0]})


def _local(fun, x0, bound: float, maxiter: int):
    """Minimize ``fun`` over ``[-bound, bound]^n`` from ``x0`` (L-BFGS-B, FD gradients).

    ``fun`` maps points ``(m, n)`` to values ``(m,)``.  The ``n`` points of
    each forward-difference gradient are evaluated in one call of ``fun``
    (scipy's ``workers`` hook), the same points and values as one at a time.
    """
    import scipy.optimize   # here: an evaluation imports this package, not the optimizer

    def one(x):
        return float(fun(np.asarray(x, dtype=float)[None])[0])

    def batch(_, xs):
        return list(fun(np.array(list(xs), dtype=float)))

    res = scipy.optimize.minimize(one, np.clip(x0, -bound, bound), method="L-BFGS-B",
                                  bounds=[(-bound, bound)] * len(x0),
                                  options={"maxiter": maxiter, "eps": 1e-7, "workers": batch})
    return res.x, float(res.fun)


def distinct_starts(values: np.ndarray, pts: np.ndarray, n: int, worse_is_larger: bool):
    """Indices (point, segment) of the n worst finite values, distinct points."""
    v = np.where(np.isfinite(values), values, -np.inf if worse_is_larger else np.inf)
    order = np.argsort(-v if worse_is_larger else v, axis=None, kind="stable")
    out, seen = [], set()
    for flat in order:
        i, s = np.unravel_index(flat, v.shape)
        if not np.isfinite(v[i, s]) or i in seen:
            continue
        seen.add(i)
        out.append((int(i), int(s)))
        if len(out) == n:
            break
    return out


def _search_radius(loop: BoxLoop, pts, r, starts: int, bound: float, maxiter: int):
    """Local maximization of each slope's radius from the worst starts."""
    best = None
    for i, s in distinct_starts(r, pts, starts, True):
        x, f = _local(lambda t, s=s: -loop.radii(t, s)[0][:, 0], pts[i], bound, maxiter)
        cand = (-f, x, s) if -f >= r[i, s] else (r[i, s], pts[i], s)
        if best is None or cand[0] > best[0]:
            best = cand
    return best


def _confirm_radius(loop: BoxLoop, point, segment) -> WorstCase:
    member = loop.box.members(point, loop.delay)[segment]
    poles = member.closed_loop_poles(loop.ctrl)
    r_fast = float(loop.radii(point)[0][0, segment])
    j = int(np.argmax(np.abs(poles) + TIE_BREAK * (poles.imag >= 0)))
    pole = poles[j] if poles[j].imag >= 0 else np.conj(poles[j])
    r = float(np.abs(poles).max())
    return WorstCase("radius", r, np.array(point), loop.box.factors(point), int(segment),
                     float(member.k1), complex(pole), float(abs(np.angle(pole)) / loop.h),
                     abs(r - r_fast) < CONFIRM_TOL)


_MARGIN_FIELDS = {"disk": ("disk_alpha", "disk_omega", None),
                  "gain_upper": ("gm_upper", "gm_upper_omega", "gm_upper"),
                  "gain_lower": ("gm_lower", "gm_lower_omega", "gm_lower"),
                  "delay": ("dm", "dm_omega", "delay")}


def _exact_margins(loop: BoxLoop, point, segment):
    """``loop_margins`` (refined grid, pole cross-checks) of one point's member."""
    from .margins import loop_margins

    member = loop.box.members(point, loop.delay)[segment]
    return member, loop_margins(loop.ctrl, member)


def _as_worst(loop, q, point, segment, member, lm) -> WorstCase:
    value_f, omega_f, check = _MARGIN_FIELDS[q]
    ok = lm.stable and (check is None or lm.checks.get(check, True))
    poles = member.closed_loop_poles(loop.ctrl)
    j = int(np.argmax(np.abs(poles)))
    return WorstCase(q, float(getattr(lm, value_f)), np.array(point), loop.box.factors(point),
                     int(segment), float(member.k1), complex(poles[j]),
                     float(getattr(lm, omega_f)), bool(ok))


def _search_margins(loop: BoxLoop, pts, starts: int, maxiter: int, g: dict | None = None
                    ) -> dict:
    """Worst disk / gain / delay margins over the stable points, locally refined.

    The grid screen ``g`` (:meth:`BoxLoop.margins` of ``pts``, computed when
    not given) ranks the points; each start and its local optimum are then
    recomputed exactly (``loop_margins``) and the exact worst is kept.
    """
    g = loop.margins(pts) if g is None else g
    out, exact = {}, {}
    for q in ("disk", "gain_upper", "gain_lower", "delay"):
        larger_worse = QUANTITIES[q][2]
        sign = -1.0 if larger_worse else 1.0
        cands = []
        for i, s in distinct_starts(g[q], pts, starts, larger_worse):
            def fun(t, s=s, q=q):
                v = loop.margins(t, s)[q][:, 0]
                return np.where(np.isfinite(v), sign * v, 1e6)
            x, _ = _local(fun, pts[i], 1.0, maxiter)
            cands += [(pts[i], s), (x, s)]
        best = None
        for p, s in cands:
            key = (tuple(np.round(p, 12)), s)
            if key not in exact:
                exact[key] = _exact_margins(loop, p, s)
            member, lm = exact[key]
            if not lm.stable:
                continue
            v = sign * getattr(lm, _MARGIN_FIELDS[q][0])
            if math.isfinite(v) and (best is None or v < best[0]):
                best = (v, p, s, member, lm)
        if best is not None:
            out[q] = _as_worst(loop, q, best[1], best[2], best[3], best[4])
    return out


def _confirm_upper(loop: BoxLoop, point) -> tuple[float, int, float]:
    """Critical frequency, segment and radius of a destabilizing point, by its member's poles
    (an independent path: ``Plant.linear`` and ``FamilyMember``)."""
    rr, _ = loop.radii(point)
    seg = int(np.argmax(rr[0]))
    poles = loop.box.members(point, loop.delay)[seg].closed_loop_poles(loop.ctrl)
    pole = poles[int(np.argmax(np.abs(poles)))]
    return float(abs(np.angle(pole)) / loop.h), seg, float(np.abs(pole))


def ray_scales(radius_of, points, iters: int = 40) -> np.ndarray:
    """Smallest ``s`` in (0, 1] with ``radius_of(s t) >= 1`` for each unstable ``t``
    (bisection; ``radius_of`` maps points ``(P, n)`` to their largest radius ``(P,)``).

    The bisections of all the points advance together, one batched call per step.
    """
    points = np.atleast_2d(np.asarray(points, dtype=float))
    lo, hi = np.zeros(len(points)), np.ones(len(points))
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        bad = radius_of(mid[:, None] * points) >= 1.0
        hi, lo = np.where(bad, mid, hi), np.where(bad, lo, mid)
    return hi


def nearest_ray(radius_of, points, radii, candidates: int = RAY_CANDIDATES,
                iters: int = 40) -> tuple[float, np.ndarray]:
    """Box scale and point of the nearest instability on the rays of unstable ``points``.

    The ``candidates`` most unstable of them (``radii``) are bisected
    :data:`RAY_COARSE` steps, the :data:`RAY_FINE` nearest the nominal then
    ``iters`` steps (:func:`ray_scales`).
    """
    points = np.atleast_2d(np.asarray(points, dtype=float))
    pick = points[np.argsort(-np.asarray(radii), kind="stable")[:candidates]]
    coarse = ray_scales(radius_of, pick, RAY_COARSE) * np.abs(pick).max(axis=1)
    pick = pick[np.argsort(coarse, kind="stable")[:RAY_FINE]]
    pts = ray_scales(radius_of, pick, iters)[:, None] * pick
    j = int(np.argmin(np.abs(pts).max(axis=1)))
    return float(np.abs(pts[j]).max()), pts[j]


def _upper_margin(loop: BoxLoop, unit_pts, found, starts, maxiter, k_search,
                  rounds=UPPER_ROUNDS):
    """Destabilizing bound on the margin: ray bisection, then search the smaller box.

    ``found``: unstable points already known inside the unit box.  Without
    any, the box scaled by ``k_search`` is searched first.  Each round
    bisects the rays of the unstable points (:func:`nearest_ray`) and
    searches the box just inside the smallest scale found; the rounds stop
    when one brings no nearer destabilizing point.  Returns that scale and
    its point (or None).
    """
    def radius_of(p):
        return loop.radii(p)[0].max(axis=1)

    def unstable_in(k, n_starts):
        pts = unit_pts * k
        r, _ = loop.radii(pts)
        rmax = r.max(axis=1)
        bad = np.flatnonzero(rmax >= 1)
        cands, radii = list(pts[bad]), list(rmax[bad])
        top = _search_radius(loop, pts, r, n_starts, k, maxiter)
        if top is not None and top[0] >= 1:
            cands.append(top[1])
            radii.append(top[0])
        return cands, radii

    if found:
        cands, radii = list(found), radius_of(np.array(found))
    else:
        cands, radii = unstable_in(k_search, starts)
    if not cands:
        return None, None
    box_k, best_pt = nearest_ray(radius_of, cands, radii)
    for _ in range(rounds):
        cands, radii = unstable_in(box_k * (1 - SCALE_INSET), starts)
        if not cands:
            break
        k, pt = nearest_ray(radius_of, cands, radii)
        if k >= box_k:
            break
        box_k, best_pt = k, pt
    return box_k, best_pt


def robust_stability(ctrl: DiscreteController, box: UncertaintyBox, samples: int = 1024,
                     seed: int = 0, method: str = "sobol", starts: int = 3,
                     maxiter: int = 30, max_corners: int = 4096, margins: bool = True,
                     certify: bool = True, certify_budget: int = 4000,
                     certify_steps: int = 1, upper: bool = True,
                     delay: int | None = None,
                     progress: Callable[[str, float], None] | None = None) -> RobustStability:
    """Worst-case stability and margins of ``ctrl`` over ``box`` (module docstring).

    Parameters
    ----------
    ctrl : DiscreteController
    box : UncertaintyBox
    samples : int
        Space-filling points on top of the nominal and the corners.
    seed : int
        Seed of the samples: same seed, same result, bit for bit.
    method : {"sobol", "lhs", "uniform"}
    starts : int
        Local optimizations per quantity (from the worst points found).
    maxiter : int
        Iterations of each local optimization.
    max_corners : int
        Evaluate the ``2^n`` corners when there are at most this many.
    margins : bool
        Also search the disk, gain and delay margins.
    certify : bool
        Compute the guaranteed lower bound on the margin.
    certify_budget : int
        Items (frequency interval x sub-box) per gear segment and attempt of
        the certificate (:func:`certify_result`).
    certify_steps : int
        Attempts of the certificate's scale search (each a bisection step).
    upper : bool
        Search the destabilizing scale (``margin_upper``); without it only
        the unit box is searched (``searched_scale`` 1) and nothing is
        certified.
    delay : int, optional
        Measurement delay in samples (default: the benchmark's).
    progress : callable, optional
        ``progress(stage, fraction)`` as each stage starts: ``"screen"``,
        ``"searches"``, ``"upper bound"``, ``"certification"``.

    Returns
    -------
    RobustStability

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> box = UncertaintyBox.from_ranges({"k1": 0.3})
    >>> res = robust_stability(reference_pid(), box, samples=16, margins=False, certify=False)
    >>> res.stable, res.worst["radius"].confirmed, res.margin_upper is None
    (True, True, True)
    """
    t0 = time.perf_counter()
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 0:
        raise UncertaintyError(f"samples must be an integer >= 0, got {samples!r}")
    tick = progress or (lambda stage, fraction=0.0: None)
    # imported and loaded from numba's cache while the screen's first eigenvalues compute
    _prefetch("scipy.optimize", warm=("robustdesign.analysis._margins_kernel",))
    tick("screen", 0.0)
    loop = BoxLoop(ctrl, box, delay)
    # the samples (scipy.stats.qmc's import, mostly) are drawn while the corners are screened
    sampled = _start(loop.threads, box.sample, int(samples), seed, method) if samples else None
    pts, screen = _screen(loop, _candidates(box, 0, seed, method, max_corners), margins)
    if sampled is not None:
        more, more_screen = _screen(loop, sampled.result(), margins)
        pts = np.concatenate([pts, more])
        screen = {q: np.concatenate([screen[q], more_screen[q]]) for q in screen}
    r = screen["radius"]
    screen = screen if margins else None
    tick("searches", 0.0)
    # the margin searches do not depend on the radius' search: beside it, on a thread
    side = (_start(loop.threads, _search_margins, loop, pts, starts, maxiter, screen)
            if margins else None)
    top = _search_radius(loop, pts, r, starts, 1.0, maxiter)
    worst = {"radius": _confirm_radius(loop, top[1], top[2])}
    unstable = [pts[i] for i in np.flatnonzero(r.max(axis=1) >= 1)]
    if worst["radius"].value >= 1:
        unstable.append(top[1])
    k_search = min(4.0, box.max_scale * (1 - 1e-3)) if upper else 1.0
    tick("upper bound", 0.0)
    k_upper, crit_pt = None, None
    if upper:
        # the worst points of the unit box, scaled, are the likeliest to destabilize a
        # scaled box; the corners too, as the mode that does may not be the unit box's worst
        n_corners = 2 ** box.dim if 2 ** box.dim <= max_corners else 0
        order = np.argsort(-r.max(axis=1), kind="stable")[:max(64, min(len(pts), 512))]
        order = np.concatenate([order, np.setdiff1d(np.arange(1, 1 + n_corners), order)])
        k_upper, crit_pt = _upper_margin(loop, pts[order], unstable, starts, maxiter, k_search)
    critical, crit = worst["radius"].omega, {}
    if crit_pt is not None:
        critical, seg, radius = _confirm_upper(loop, crit_pt)
        crit = dict(critical_point=crit_pt, critical_segment=seg, critical_radius=radius,
                    critical_factors={k: round(v, 6) for k, v in box.factors(crit_pt).items()})
    if side is not None:
        worst.update(side.result())
    influence = _influence(pts, r[:, worst["radius"].segment], box.names)
    res = RobustStability(ctrl.name, box.name, bool(worst["radius"].value < 1 and not unstable),
                          worst, None, k_upper, critical, k_search, loop.evaluations,
                          time.perf_counter() - t0, None, influence, loop, (pts, r), **crit)
    if certify and k_search > 1:
        tick("certification", 0.0)
        res = certify_result(res, certify_steps, certify_budget)
    return res


def certify_result(res: RobustStability, steps: int = 1, budget: int = 4000,
                   first: float = 0.5) -> RobustStability:
    """``res`` with the certified lower bound on the margin (``margin_lower``, ``certificate``).

    :func:`~robustdesign.analysis.box_certificate.certified_margin` (zero
    exclusion over frequency intervals and sub-boxes) up to the destabilizing
    scale found, or the searched scale when none was found: ``steps``
    attempts from ``first`` times that scale, ``budget`` items per gear
    segment and attempt.  A controller the test cannot handle (two
    integrators, a pole on the unit circle) falls back on the small-gain
    bound of :mod:`robustdesign.analysis.certify`.
    """
    from . import zero_exclusion as zx
    from .box_certificate import certified_margin

    t0 = time.perf_counter()
    upper = res.margin_upper
    k_max = upper if upper is not None else res.searched_scale
    loop = res.loop
    try:
        zx.ControllerFactor(loop.ctrl, loop.delay)
    except zx.CertificateError:
        from .certify import certified_margin as small_gain

        lower, cert = small_gain(loop, k_max, budget=2)
    else:
        lower, cert, _ = certified_margin(loop.ctrl, loop.box, k_max, loop.delay, steps=steps,
                                          budget=budget, first=first)
    if lower is not None and upper is not None and lower > upper:
        raise RuntimeError(f"internal error: certified margin {lower:g} exceeds the "
                           f"destabilizing scale {upper:g}")
    return replace(res, margin_lower=lower, certificate=cert if cert is not None else False,
                   seconds=res.seconds + time.perf_counter() - t0)


def _start(threads: int, fn, *args):
    """:func:`robustdesign.parallel.beside` (a future of ``fn(*args)``)."""
    from ..parallel import beside

    return beside(threads, fn, *args)


_WARMED: set = set()


def _prefetch(*modules: str, warm: tuple[str, ...] = ()) -> None:
    """Import ``modules`` and run the ``warm_up()`` of the kernel modules ``warm`` (once a
    process) on a background thread: numpy's batches run without the GIL meanwhile."""
    import importlib
    import sys
    import threading

    todo = [m for m in modules if m not in sys.modules]
    kernels = [m for m in warm if m not in _WARMED]
    _WARMED.update(kernels)

    def run():
        for m in todo:
            importlib.import_module(m)
        for m in kernels:
            importlib.import_module(m).warm_up()

    if todo or kernels:
        threading.Thread(target=run, name="robustdesign-import", daemon=True).start()


def _influence(pts, r, names) -> dict:
    """Least-squares slope of ``r`` on each normalized coordinate (with intercept)."""
    X = np.column_stack([np.ones(len(pts)), pts])
    coef, *_ = np.linalg.lstsq(X, r, rcond=None)
    return {n: float(c) for n, c in zip(names, coef[1:])}
