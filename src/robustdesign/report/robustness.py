"""The report's section "Robustness over the boxes": every C2 over the M1 and M2 boxes.

For each design of a :class:`~robustdesign.report.collect.ReportData` and each
box of the definition (BENCHMARK.md, "Uncertainty boxes"), the linear
worst-case search of :func:`robustdesign.analysis.robust.robust_stability`
(largest closed-loop spectral radius, smallest margins, the bounds on the
stability margin ``k``) and the nonlinear search of
:func:`robustdesign.evaluation.worstcase.worst_case_performance` (settling
times, torque noise, limit cycles with the evaluator), started from the
linear worst points.  The cost V and the benchmark's verdicts stay on the
listed models; this section says whether a design also holds between them.
"""
from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path
from typing import Callable

import numpy as np

from ..controller import REFERENCE_NAME
from ..evaluation.boxcheck import BoxResult, BoxSettings, check_box
from .html import Cell, Section, Table

__all__ = ["BoxSettings", "BoxResult", "box_robustness", "robustness_section",
           "robustness_figure", "robustness_figures", "trade_off_figure", "load_front"]

#: The tuner's front (``designs/front.py --collect``), beside the designs' folder.
FRONT_FILE = Path("front") / "front.json"


def box_robustness(data, settings: BoxSettings = BoxSettings(),
                   progress: Callable[[str, int, int], None] | None = None,
                   cache=None, workers: int = 1) -> list[BoxResult]:
    """Search every design's C2 over every box of the definition.

    ``cache`` (a :class:`~robustdesign.report.cache.BoxCache`) reads back an
    analysis whose controller, definition, box, settings and code are
    unchanged and keeps the ones computed; the result says which
    (:attr:`BoxResult.cached`).  The analyses to compute run on ``workers``
    processes (each is the same wherever it runs).  ``progress(text, done,
    total)`` after each.

    Examples
    --------
    >>> from robustdesign.report import collect
    >>> import tempfile
    >>> data = collect(tempfile.mkdtemp())                     # the reference PID alone
    >>> res = box_robustness(data, BoxSettings(samples=4, runs=1, max_corners=0,
    ...                                        certify=False, margins=False, local_starts=1,
    ...                                        local_iterations=1))
    >>> [(r.design, r.box) for r in res]
    [('reference PID', 'M1'), ('reference PID', 'M2')]
    """
    from .cache import key

    bench = data.bench
    jobs = [(d.name, d.c2, s, _stored(data.designs_dir, d.name, s))
            for d in data.designs for s in bench.uncertainty]
    keys = [key(c2, bench, "box analysis", _box(bench, s).parameters, s, settings, name,
                None if cert is None else cert.to_dict())
            if cache is not None else None for name, c2, s, cert in jobs]
    out: list = [_read(cache, k) for k in keys]
    todo = [i for i, r in enumerate(out) if r is None]
    done = 0

    def report(i: int) -> None:
        nonlocal done
        done += 1
        if progress:
            how = "read back from the cache" if out[i].cached else "analysed"
            progress(f"{jobs[i][0]} over box {jobs[i][2]} ({how})", done, len(jobs))

    for i in (i for i, r in enumerate(out) if r is not None):
        report(i)
    job = _BoxJob(bench, settings)
    for i, res in zip(todo, map_jobs(job, [jobs[i] for i in todo], workers)):
        out[i] = res
        if cache is not None:
            cache.put(keys[i], res)
        report(i)
    return out


def _stored(designs_dir, name: str, set: str):
    """The shipped certificate of ``name``'s C2, if any and readable
    (:func:`~robustdesign.analysis.box_certificate.shipped_certificate`)."""
    from ..analysis.box_certificate import load_certificate, shipped_certificate

    path = shipped_certificate(designs_dir, f"{name}_C2", set) if designs_dir else None
    if path is None:
        return None
    try:
        return load_certificate(path)
    except ValueError:
        return None                      # unreadable: computed instead, like a missing one


def _read(cache, k):
    """The stored box analysis of key ``k`` marked as read back, or None."""
    res = cache.get(k) if cache is not None else None
    return replace(res, cached=True) if isinstance(res, BoxResult) else None


def _box(bench, s: str):
    from ..analysis.uncertainty import UncertaintyBox

    return UncertaintyBox.from_benchmark(bench, s)


class _BoxJob:
    """Picklable task: the box analysis of one ``(design, C2, set)``."""

    def __init__(self, bench, settings: BoxSettings):
        self.bench, self.settings = bench, settings

    def __call__(self, item) -> BoxResult:
        name, c2, s, cert = item
        try:
            return check_box(c2, _box(self.bench, s), s, self.settings, name=name,
                             certificate=cert)
        except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            # one design the analysis cannot handle (e.g. a loop with a pole on the
            # frequency grid) is reported as such; the others are still analysed
            return BoxResult(name, s, error=" ".join(str(exc).split()))


def map_jobs(job, items: list, workers: int):
    """``job`` of each item, yielded in order: here, or on a pool of ``workers`` processes."""
    if workers <= 1 or len(items) < 2:
        for x in items:
            yield job(x)
        return
    from ..parallel import ProcessBackend

    with ProcessBackend(workers=min(workers, len(items))) as pool:
        yield from pool.imap(job, items)


def _where(factors: dict) -> str:
    from ..analysis.uncertainty import off_nominal

    return off_nominal(factors, ".2f", ", ", eq=" ")


def _bound(x, none: str) -> str:
    return none if x is None else f"{x:.3g}"


def _row(r: BoxResult) -> list:
    if r.error is not None:
        return [Cell(r.design), Cell(r.box), Cell("not analysed", "fail", r.error)] + [
            Cell("\u2013")] * 6
    lin, nl = r.linear, r.nonlinear
    w = lin.worst["radius"]
    disk = lin.worst.get("disk")
    settle = [q for q in nl.worst if q.startswith("Ts")]
    ts_q = max(settle, key=lambda q: nl.worst[q][0]) if settle else None
    ts = f"{nl.worst[ts_q][0]:.2f} s ({ts_q})" if ts_q else "\u2013"
    tn = nl.worst.get("TNOISE")
    verdict = Cell("holds" if r.holds else "fails", "pass" if r.holds else "fail",
                   "" if r.holds else (f"{len(nl.failures)} of {nl.runs} runs violate"
                                       if nl.failures else "linearized loop unstable"))
    return [Cell(r.design), Cell(r.box), verdict,
            Cell(f"{w.value:.6f}", "fail" if w.value >= 1 else "",
                 f"k1 = {w.k1:.4g} Nm/rad; {_where(w.factors)}"),
            Cell(_bound(lin.margin_lower, "not computed" if lin.certificate is None
                        else "none certified") + (" (proven over the box)" if lin.proven else ""),
                 "pass" if lin.proven else ""),
            Cell(_bound(lin.margin_upper, f"none up to x{lin.searched_scale:.3g}")),
            Cell("\u2013" if disk is None else f"{disk.value:.3g}"),
            Cell(ts), Cell("\u2013" if tn is None else f"{tn[0]:.2f} Nm")]


def robustness_section(results: list[BoxResult], settings: BoxSettings,
                       figures: list = ()) -> Section:
    """The section of the page: one row per design and box."""
    head = ["design", "box", "verdict", "worst radius (where)", "margin k: lower",
            "margin k: upper", "worst disk margin", "worst settling", "worst TNOISE"]
    note = (f"Each C2 searched over the uncertainty boxes of the definition (BENCHMARK.md, "
            f"'Uncertainty boxes'): the linearized loop at every gear slope over the nominal, "
            f"the corners and {settings.samples} Sobol' points, then local optimization from "
            f"the worst; the nonlinear evaluator on {settings.runs} Sobol' points plus the "
            f"linear worst points{' and every corner' if settings.nonlinear_corners else ''}, "
            f"refined from the worst (seed {settings.seed}).  A found "
            "instability or violation is certain; 'holds' means the search found none.  The "
            "margin k is the factor by which the box can grow about the nominal before the "
            "loop goes unstable: the upper bound is a destabilizing point found, the lower "
            "bound is proven (zero exclusion on the sampled loop over frequency intervals "
            "and sub-boxes, and passivity of the collocated arm where the controller's phase "
            "lead makes Re K < 0, analysis.zero_exclusion): for a C2 with a certificate in "
            "designs/certificates, that certificate, checked; for the others a quick one, one "
            "attempt at half the upper bound (`robustdesign robust --certify-steps N` searches "
            "it closer).  A "
            "lower bound of at least 1 proves the whole box stable; 'holds' otherwise means "
            "no instability or violation was found.  The cost V stays on the listed models.  ")
    from .verdict import RATIO_DEFINITION

    note += RATIO_DEFINITION
    cached = [f"{r.design} over {r.box}" for r in results if r.cached]
    if cached:
        note += ("  Read back from the cache (controller, definition, box, settings and code "
                 "unchanged since they were computed): " + ", ".join(cached)
                 + ("; the others computed for this page." if len(cached) < len(results)
                    else "; none computed for this page."))
    table = Table("robustness", "Robustness of every C2 over the M1 and M2 boxes", head,
                  [_row(r) for r in results])
    return Section("robustness", "Robustness over the boxes", note, [table], list(figures))


def robustness_figure(results: list[BoxResult], stem: str = "robustness_map"):
    """``(stem, figure, caption)`` of the worst case of the box with the largest radius."""
    results = [r for r in results if r.error is None]
    if not results:
        return None
    worst = max(results, key=lambda r: r.linear.worst["radius"].value)
    w = worst.linear.worst["radius"]
    fig = worst.linear.plot()
    caption = (f"Closed-loop spectral radius of {worst.design} C2 over box {worst.box} at "
               f"k1 = {w.k1:.4g} Nm/rad, over its two most influential parameters (the others "
               f"at the worst point found, radius {w.value:.6f}); the unit level marked")
    return stem, fig, caption


def robustness_figures(results: list[BoxResult]) -> list:
    """One radius map per design: :func:`robustness_figure` of its boxes, in order."""
    out = []
    for design in dict.fromkeys(r.design for r in results):
        slug = "".join(ch if ch.isalnum() else "_" for ch in design).strip("_").lower()
        fig = robustness_figure([r for r in results if r.design == design],
                                f"robustness_map_{slug}")
        if fig is not None:
            out.append(fig)
    return out


def trade_off_figure(data, results: list[BoxResult], box: str = "M2"):
    """``(stem, figure, caption)``: each design's V against its margin over ``box``
    (proven and found, :func:`robustdesign.plotting.robust.plot_trade_off`); None
    when no design has both."""
    from ..plotting.robust import plot_trade_off

    by_name = {r.design: r for r in results if r.box == box and r.error is None}
    points, left_out = [], ""
    for d in data.designs:
        r = by_name.get(d.name)
        if r is None or d.evaluation.V is None:
            continue
        if d.name == REFERENCE_NAME:          # the reference, far above: named, not drawn
            lin = r.linear
            left_out = (f"  The reference PID (V {d.evaluation.V:.1f}, proven x"
                        f"{_bound(lin.margin_lower, 'none')}, destabilized x"
                        f"{_bound(lin.margin_upper, 'none found')}) is left off the axes.")
            continue
        lin = r.linear
        points.append((d.name, float(d.evaluation.V), lin.margin_lower, lin.margin_upper,
                       float(lin.searched_scale)))
    if not points:
        return None
    front = load_front(data.designs_dir) if box == "M2" and data.designs_dir else []
    caption = (f"Cost against robustness: each design's V (the benchmark cost of its pair) "
               f"against the scale of the {box} box about the nominal up to which its C2 is "
               f"proven stable (o, the certificate) and at which the search found an unstable "
               f"model (x; an arrow: none found up to that scale).  Right of the dashed line "
               f"the box itself holds.{left_out}{_front_caption(front)}")
    rows = [(r["margin_asked"], r["V"], r["margin_lower"], r["margin_upper"]) for r in front]
    return "trade_off", plot_trade_off(points, box, front=rows), caption


def _front_caption(front: list[dict]) -> str:
    if not front:
        return ""
    def one(r):
        asked = "no box" if r["margin_asked"] is None else f"x{r['margin_asked']:g} asked"
        found = "none found" if r["margin_upper"] is None else f"x{r['margin_upper']:.3f}"
        return f"{asked}: V {r['V']:.1f}, found {found}"
    return ("  Dotted: the tuner's front, polished's C2 re-tuned for each robust stability "
            "margin asked on M2 with every other box requirement kept (designs/front.py), "
            "with polished's C1: " + "; ".join(one(r) for r in front) + ".")


def load_front(designs_dir) -> list[dict]:
    """The tuner's front beside ``designs_dir`` (``../front/front.json``); [] when absent.

    Each row: ``margin_asked`` (None: no box requirement), ``V``, ``margin_lower``
    and ``margin_upper`` (None: none proven, none found), as ``designs/front.py
    --collect`` writes them.

    Raises
    ------
    ValueError
        The file is not such a list (names the file and the row).
    """
    path = Path(designs_dir).parent / FRONT_FILE
    if not path.is_file():
        return []
    try:
        rows = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not JSON ({exc})") from None
    if not isinstance(rows, list):
        raise ValueError(f"{path}: expected a list of front points")
    for i, r in enumerate(rows):
        keys = ("margin_asked", "V", "margin_lower", "margin_upper")
        if not isinstance(r, dict) or any(k not in r for k in keys):
            raise ValueError(f"{path}: point {i} lacks one of {', '.join(keys)}")
        values = [r["V"]] + [r[k] for k in keys if k != "V" and r[k] is not None]
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in values):
            raise ValueError(f"{path}: point {i} has a value that is not a finite number")
    return rows
