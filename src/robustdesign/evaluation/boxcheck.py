"""Does a C2 hold on a whole uncertainty box?  The linear and the nonlinear search, together.

A C2 holds on a box (BENCHMARK.md, "Uncertainty boxes") when every model in
it meets its set's requirements.  :func:`check_box` runs the two searches
of the analysis layer on one controller and one box:

1. the linearized loop at every gear slope over the nominal, the corners and
   ``samples`` Sobol' points, refined locally from the worst
   (:func:`robustdesign.analysis.robust.robust_stability`);
2. the nonlinear evaluator (settling in the set's band and time, torque
   noise, limit cycles) on ``runs`` Sobol' points plus the linear worst
   points, refined by compass search
   (:func:`robustdesign.evaluation.worstcase.worst_case_performance`).

A found violation is certain; "holds" means the searches found none.  With
``radius_limit < 1`` and ``ratio_limit < 1`` the check asks for a margin (no
pole modulus above ``radius_limit``, no requirement used beyond
``ratio_limit`` of its limit); the points that break it are
:meth:`BoxResult.offending`, which is what the robust tuner
(:func:`robustdesign.design.tune.tune_robust`) adds as scenarios.  The
report's section "Robustness over the boxes" is this check on every design.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["BoxSettings", "BoxResult", "Offender", "check_box", "search_box"]

#: Two offenders whose box points differ by at most this in every coordinate are the
#: same one (listed once).
SAME_POINT_TOL = 1e-6


@dataclass(frozen=True)
class BoxSettings:
    """Budget and thresholds of a box check (the defaults are those of ``make report``).

    ``samples`` space-filling points of the linear search (on top of the
    nominal and the corners when there are at most ``max_corners``), ``runs``
    Sobol' points of the nonlinear search (on top of the linear worst points),
    ``seed`` for both: same settings, same result, bit for bit.  ``certify``
    computes the guaranteed lower bound on the margin, ``margins`` the worst
    disk, gain and delay margins.  ``radius_limit`` and ``ratio_limit`` are
    the margins :attr:`BoxResult.within` asks for (1.0: the requirements).
    ``local_starts`` and ``local_iterations``: the nonlinear search's compass
    searches from its worst points (``starts`` and ``iterations`` of
    :func:`~robustdesign.evaluation.worstcase.worst_case_performance`).
    ``nonlinear_corners`` also runs the nonlinear evaluator at every corner
    (when there are at most ``max_corners``): settling times are often
    worst at a corner the linear search does not rank high.
    ``stability_scale > 1`` also searches the box grown by that factor about
    its nominal for an unstable point (radius at or above 1): a robust
    stability margin of at least ``stability_scale``, in robstab's sense.
    """

    samples: int = 256
    runs: int = 8
    seed: int = 0
    max_corners: int = 4096
    certify: bool = True
    margins: bool = True
    radius_limit: float = 1.0
    ratio_limit: float = 1.0
    local_starts: int = 2
    local_iterations: int = 2
    nonlinear_corners: bool = False
    stability_scale: float = 1.0

    def __post_init__(self):
        if not 0.0 < self.radius_limit <= 1.0:
            raise ValueError(f"radius_limit must lie in (0, 1], got {self.radius_limit!r}")
        if not 0.0 < self.ratio_limit <= 1.0:
            raise ValueError(f"ratio_limit must lie in (0, 1], got {self.ratio_limit!r}")
        if not (np.isfinite(self.stability_scale) and self.stability_scale >= 1.0):
            raise ValueError(f"stability_scale must be a finite number >= 1, got "
                             f"{self.stability_scale!r}")
        if self.local_starts < 0 or self.local_iterations < 0:
            raise ValueError("local_starts and local_iterations must be >= 0, got "
                             f"{self.local_starts!r} and {self.local_iterations!r}")


@dataclass(frozen=True)
class Offender:
    """A point of a box where a check's margin is broken.

    ``point`` in the box's normalized coordinates, ``factors`` all twelve
    factors, ``why`` "radius 1.00021 at k1 = 130 Nm/rad" or "Ts3 / limit =
    0.97", ``value`` the radius or the requirement ratio.  ``linear_only``:
    an unstable point of the grown box (``BoxSettings.stability_scale``),
    outside the box, where only stability is asked for (``point`` in the
    grown box's coordinates).
    """

    box: str
    point: np.ndarray
    factors: dict
    why: str
    value: float
    linear_only: bool = False


@dataclass(frozen=True, eq=False)
class BoxResult:
    """One controller over one box: the linear and the nonlinear worst cases.

    ``linear`` is a :class:`~robustdesign.analysis.robust.RobustStability`,
    ``nonlinear`` a :class:`~robustdesign.evaluation.worstcase.WorstPerformance`;
    ``error`` says why the analysis could not be made (both None then).
    ``cached`` is True when the result was read back from the report's cache
    (:mod:`robustdesign.report.cache`) rather than computed.  ``margin`` is
    the linear search over the grown box when ``settings.stability_scale > 1``.
    """

    design: str
    box: str
    linear: object = None
    nonlinear: object = None
    error: str | None = None
    settings: BoxSettings | None = None
    linear_offenders: tuple = ()
    cached: bool = False
    margin: object = None

    @property
    def holds(self) -> bool:
        """No unstable point and no requirement violation found (False if not analysed)."""
        return self.error is None and bool(self.linear.stable and self.nonlinear.met)

    @property
    def worst_radius(self) -> float:
        """Largest closed-loop pole modulus found (inf if not analysed)."""
        return np.inf if self.error else float(self.linear.worst["radius"].value)

    @property
    def worst_ratio(self) -> float:
        """Largest requirement ratio found: settling / limit, TNOISE / limit (inf: unstable)."""
        if self.error:
            return np.inf
        return float(self.nonlinear.worst_ratio.ratio(self.linear.loop.box.bench))

    @property
    def within(self) -> bool:
        """Holds with the settings' margins: radius below ``radius_limit``, ratio below
        ``ratio_limit``."""
        s = self.settings or BoxSettings()
        return (self.holds and self.worst_radius < s.radius_limit
                and self.worst_ratio < s.ratio_limit and self.margin_radius < 1.0)

    @property
    def margin_radius(self) -> float:
        """Largest closed-loop pole modulus found over the grown box (0 when not asked)."""
        if self.error:
            return np.inf
        return 0.0 if self.margin is None else float(self.margin.worst["radius"].value)

    def offending(self, limit: int = 4) -> list[Offender]:
        """Up to ``limit`` distinct points breaking the margins, the worst first.

        The worst-radius point found by local optimization, then sampled
        points with a radius at or above ``radius_limit`` (distinct, worst
        first), then the nonlinear verdicts at or above ``ratio_limit``, then
        the grown box's worst point (``linear_only``) if it is unstable
        (radius at or above 1).
        """
        if self.error:
            return []
        s = self.settings or BoxSettings()
        bench = self.linear.loop.box.bench
        out: list[Offender] = []
        w = self.linear.worst["radius"]
        if w.value >= s.radius_limit:
            out.append(Offender(self.box, np.asarray(w.point, float), w.factors,
                                f"radius {w.value:.6f} at k1 = {w.k1:.4g} Nm/rad", w.value))
        out += list(self.linear_offenders)
        nl = sorted(self.nonlinear.failures + [self.nonlinear.worst_ratio],
                    key=lambda v: -v.ratio(bench))
        for v in nl:
            r = v.ratio(bench)
            if r >= s.ratio_limit and v.point is not None:
                why = v.failures[0] if v.failures else f"requirement ratio {r:.3f}"
                out.append(Offender(self.box, np.asarray(v.point, float), v.factors, why, r))
        distinct: list[Offender] = []
        for o in out:
            if all(np.max(np.abs(o.point - d.point)) > SAME_POINT_TOL for d in distinct):
                distinct.append(o)
        grown = self.margin.worst["radius"] if self.margin is not None else None
        if grown is not None and grown.value >= 1.0:
            o = Offender(self.box, np.asarray(grown.point, float), grown.factors,
                         f"radius {grown.value:.6f} at k1 = {grown.k1:.4g} Nm/rad on the box "
                         f"grown x{s.stability_scale:g}", grown.value, linear_only=True)
            distinct = distinct[:max(limit - 1, 0)] + [o]
        return distinct[:limit]

    def summary(self) -> str:
        """One line: verdict, worst radius, worst requirement ratio."""
        if self.error:
            return f"{self.design} over {self.box}: not analysed ({self.error})"
        verdict = "holds" if self.holds else "FAILS"
        grown = "" if self.margin is None else (
            f", worst radius {self.margin_radius:.6f} on the box grown "
            f"x{self.settings.stability_scale:g}")
        return (f"{self.design} over {self.box}: {verdict}; worst radius "
                f"{self.worst_radius:.6f}, worst requirement ratio {self.worst_ratio:.3f} "
                f"({self.nonlinear.runs} nonlinear runs){grown}")

    __str__ = summary


def _sampled_offenders(lin, box, settings: BoxSettings, limit: int) -> tuple:
    """Distinct searched points with a radius at or above the limit, worst first."""
    from ..analysis.robust import distinct_starts

    pts, r = lin.samples
    out = []
    for i, seg in distinct_starts(r, pts, limit, True):
        if r[i, seg] < settings.radius_limit:
            break
        m = box.members(pts[i])[seg]
        out.append(Offender(box.name, pts[i], box.factors(pts[i]),
                            f"radius {r[i, seg]:.6f} at k1 = {m.k1:.4g} Nm/rad",
                            float(r[i, seg])))
    return tuple(out)


def check_box(ctrl, box, set: str | None = None, settings: BoxSettings = BoxSettings(),
              name: str | None = None, offenders: int = 0, certificate=None) -> BoxResult:
    """Search ``box`` for a point where ``ctrl`` breaks its set's requirements.

    Parameters
    ----------
    ctrl : DiscreteController
    box : UncertaintyBox
    set : str, optional
        Whose band and settling rule apply (default: the box's name).
    settings : BoxSettings
    name : str, optional
        The design's name in the result (default: the controller's).
    offenders : int
        Also collect up to this many sampled points breaking ``radius_limit``
        (for :meth:`BoxResult.offending`).
    certificate : BoxCertificate, optional
        A stored certificate of the margin, checked instead of computed.

    Returns
    -------
    BoxResult

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> from robustdesign.analysis.uncertainty import UncertaintyBox
    >>> box = UncertaintyBox.from_ranges({"k1": 0.1}, name="M1")
    >>> res = check_box(reference_pid(), box, settings=BoxSettings(samples=4, runs=1,
    ...                 certify=False, margins=False))
    >>> res.box, res.holds, res.worst_radius < 1
    ('M1', False, True)
    """
    from ..analysis.robust import robust_stability

    corners = (list(box.corners()) if settings.nonlinear_corners
               and 2 ** box.dim <= settings.max_corners else [])
    lin, nl = search_box(ctrl, box, set, samples=settings.samples, runs=settings.runs,
                         seed=settings.seed, max_corners=settings.max_corners,
                         margins=settings.margins, certify=settings.certify,
                         certificate=certificate, local_starts=settings.local_starts,
                         local_iterations=settings.local_iterations, points=corners)
    extra = _sampled_offenders(lin, box, settings, offenders) if offenders else ()
    grown = None
    if settings.stability_scale > 1.0:
        grown = robust_stability(ctrl, box.scaled(settings.stability_scale),
                                 samples=settings.samples, seed=settings.seed,
                                 max_corners=settings.max_corners, margins=False,
                                 certify=False, upper=False)
    return BoxResult(name or ctrl.name, box.name, lin, nl, settings=settings,
                     linear_offenders=extra, margin=grown)


def _stored_or_computed(lin, certificate, checked, steps: int, recompute: bool):
    """``lin`` with the stored certificate's margin when it checked, else a computed one
    (``recompute``) or none.

    ``checked``: the future of ``certificate.margin_for`` on the loop's
    controller and box, started before the linear search it does not depend on.
    """
    from dataclasses import replace

    from ..analysis.robust import certify_result

    scale, check = checked.result()
    if scale is not None:
        return replace(lin, margin_lower=scale, certificate=certificate, certificate_check=check)
    if not recompute:
        return replace(lin, margin_lower=None, certificate=False, certificate_check=check)
    return replace(certify_result(lin, steps), certificate_check=check)


def search_box(ctrl, box, set: str | None = None, *, samples: int = 1024, runs: int = 32,
               seed: int = 0, max_corners: int = 4096, margins: bool = True,
               certify: bool = True, nonlinear: bool = True, points=(), backend="serial",
               workers: int | None = None, progress=None, certify_steps: int = 1,
               certificate=None, recompute: bool = True, local_starts: int = 2,
               local_iterations: int = 2):
    """The linear search over ``box``, then the nonlinear one with the certification beside it.

    :func:`~robustdesign.analysis.robust.robust_stability` without the
    certification; then the certified lower bound
    (:func:`~robustdesign.analysis.robust.certify_result`, numpy's linear
    algebra: it runs without the GIL) on a thread while
    :func:`~robustdesign.evaluation.worstcase.worst_case_performance`
    simulates from the linear worst points plus ``points``.  The same
    results as one after the other.

    Parameters
    ----------
    ctrl : DiscreteController
    box : UncertaintyBox
    set : str, optional
        Whose band and settling rule apply (default: the box's name).
    samples, seed, max_corners, margins, certify
        As for :func:`~robustdesign.analysis.robust.robust_stability`.
    runs, backend, workers
        As ``samples``, ``backend`` and ``workers`` of
        :func:`~robustdesign.evaluation.worstcase.worst_case_performance`.
    progress : callable, optional
        ``progress(stage, fraction)``: the stages of ``robust_stability``, then
        ``"nonlinear runs"`` (fraction of the runs done), then
        ``"certification"`` if it is still running.
    nonlinear : bool
        Run the nonlinear search at all.
    points : sequence
        Normalized points the nonlinear search evaluates besides the linear
        worst points (e.g. the box's corners).
    certify_steps : int
        Attempts of the certificate's scale search (``certify_result``).
    certificate : BoxCertificate, optional
        A stored certificate: checked instead of computing one.
    recompute : bool
        Compute one when the stored certificate is rejected (else no lower bound).
    local_starts, local_iterations
        ``starts`` and ``iterations`` of the nonlinear search's compass searches.

    Returns
    -------
    (RobustStability, WorstPerformance or None)
    """
    from ..analysis.robust import THREADS, certify_result, robust_stability
    from ..parallel import beside
    from .worstcase import worst_case_performance

    set = set if set is not None else box.name
    tick = progress or (lambda stage, fraction=0.0: None)
    # checking a stored certificate needs only the controller and the box: it runs on a
    # thread from the start, where the linear search leaves a core idle
    checked = (beside(THREADS, certificate.margin_for, ctrl, box, box.bench)
               if certify and certificate is not None else None)
    lin = robust_stability(ctrl, box, samples=samples, seed=seed, max_corners=max_corners,
                           margins=margins, certify=False, progress=progress)
    if checked is not None:
        cert = beside(lin.loop.threads, _stored_or_computed, lin, certificate, checked,
                      certify_steps, recompute)
    else:
        cert = beside(lin.loop.threads, certify_result, lin, certify_steps) if certify else None
    nl = None
    if nonlinear:
        tick("nonlinear runs", 0.0)
        nl = worst_case_performance(ctrl, box, set=set, samples=runs, seed=seed,
                                    points=[w.point for w in lin.worst.values()] + list(points),
                                    backend=backend, workers=workers,
                                    starts=local_starts, iterations=local_iterations,
                                    progress=lambda done, total: tick("nonlinear runs",
                                                                      done / max(total, 1)))
    if cert is not None and not cert.done():
        tick("certification", 0.0)
    return (lin if cert is None else cert.result()), nl
