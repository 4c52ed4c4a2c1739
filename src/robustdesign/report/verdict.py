"""The report's verdict: the designs ranked, and the trade-off between cost and margin.

A design is *acceptable* when it meets every requirement of the evaluation
and, when the boxes were searched, holds on every box.  The acceptable ones
are ranked by V (lower is better); the paragraph then names the trade-off
the numbers show: the design of the lowest V against the one of the largest
worst-case delay margin over the family (the margin the benchmark's delay
test probes), and the box nearest to instability (the largest closed-loop
pole modulus found).
"""
from __future__ import annotations

import math

__all__ = ["verdict_text", "verdict_section", "summary_rows", "RATIO_DEFINITION"]

#: The definition the report gives wherever it shows a requirement ratio.
RATIO_DEFINITION = ("The requirement ratio of a C2 over a box is the largest, over the "
                    "nonlinear runs searched, of each settling time divided by its limit "
                    "(3 s for M1, 4 s for M2) and TNOISE divided by its limit (5 Nm): below "
                    "1 every run meets the requirement, 1 is at the limit, and an unstable "
                    "run counts as infinite.")


def _dm_ms(d) -> float | None:
    if d.margins is None:
        return None
    dm = d.margins.worst()["dm"][0]
    return 1e3 * dm if math.isfinite(dm) else None


def _acceptable(d, box) -> bool:
    rs = [r for r in box if r.design == d.name]
    return d.evaluation.met and all(r.error is None and r.holds for r in rs)


def verdict_text(data, box=()) -> str:
    """The verdict paragraph (module docstring) of a report's data and box results.

    Examples
    --------
    >>> from types import SimpleNamespace as NS
    >>> ev = lambda V, met: NS(V=V, met=met, failures=[] if met else [1, 2])
    >>> d = [NS(name="a", evaluation=ev(130.0, True), margins=None),
    ...      NS(name="b", evaluation=ev(125.0, True), margins=None),
    ...      NS(name="reference PID", evaluation=ev(210.0, False), margins=None)]
    >>> print(verdict_text(NS(designs=d)))
    Ranked by V among the designs that meet every requirement: 1. b (V 125.0), 2. a (V 130.0). Not acceptable: reference PID (V 210.0; 2 requirement(s) not met).
    """
    box = list(box)
    good = sorted((d for d in data.designs if _acceptable(d, box)),
                  key=lambda d: d.evaluation.V)
    bad = [d for d in data.designs if not _acceptable(d, box)]
    where = " and hold on every box searched" if box else ""
    parts = []
    if good:
        parts.append(f"Ranked by V among the designs that meet every requirement{where}: "
                     + ", ".join(f"{i}. {d.name} (V {d.evaluation.V:.1f})"
                                 for i, d in enumerate(good, start=1)) + ".")
    else:
        parts.append(f"No design meets every requirement{where}.")
    if bad:
        parts.append("Not acceptable: " + "; ".join(_why_not(d, box) for d in bad) + ".")
    parts += _trade_off(good, box)
    return " ".join(parts)


def _why_not(d, box) -> str:
    ev = d.evaluation
    v = "V unstable" if ev.V is None else f"V {ev.V:.1f}"
    fails = [f"{len(ev.failures)} requirement(s) not met"] if not ev.met else []
    fails += [f"fails on the {r.box} box" for r in box
              if r.design == d.name and (r.error is not None or not r.holds)]
    return f"{d.name} ({v}; {', '.join(fails)})"


def _trade_off(good, box) -> list[str]:
    out = []
    dms = [(d, _dm_ms(d)) for d in good if _dm_ms(d) is not None]
    if len(dms) >= 2:
        best_v = good[0]
        widest = max(dms, key=lambda x: x[1])
        dm_best = _dm_ms(best_v)
        if widest[0] is not best_v and dm_best is not None:
            out.append(f"The trade-off: {best_v.name} has the lowest cost but a worst-case "
                       f"delay margin over the family of {dm_best:.2f} ms, where "
                       f"{widest[0].name} keeps {widest[1]:.2f} ms at V "
                       f"{widest[0].evaluation.V:.1f}: the lower cost is bought with less "
                       "margin.")
        else:
            out.append(f"{best_v.name} has both the lowest cost and the largest worst-case "
                       f"delay margin over the family ({dm_best:.2f} ms).")
    held = [r for r in box if r.error is None and r.holds]
    if held:
        near = max(held, key=lambda r: r.worst_radius)
        out.append(f"Closest to instability among the boxes that hold: {near.design} on "
                   f"{near.box} (largest closed-loop pole modulus found "
                   f"{near.worst_radius:.6f}, requirement ratio {near.worst_ratio:.2f}).  "
                   + RATIO_DEFINITION)
    return out


def _fmt(x, digits: str = ".3f", none: str = "\u2013") -> str:
    return none if x is None or not math.isfinite(x) else format(x, digits)


def summary_rows(data, box=()) -> list[list[str]]:
    """One row per pair: name, V, V_nom / V1 / V2, the worst requirement ratio over M1 and
    over M2, and the margin on M2 (proven lower bound / destabilizing scale found).

    Examples
    --------
    >>> from types import SimpleNamespace as NS
    >>> ev = NS(V=130.0, sets={s: NS(V=v) for s, v in (("nom", 50.0), ("M1", 70.0),
    ...                                                   ("M2", 100.0))})
    >>> r = NS(design="a", box="M2", error=None, worst_ratio=0.8,
    ...        linear=NS(margin_lower=1.2, margin_upper=1.5, searched_scale=2.0))
    >>> summary_rows(NS(designs=[NS(name="a", evaluation=ev)]), [r])
    [['a', '130.0', '50.0 / 70.0 / 100.0', '\u2013', '0.800', '1.2 / 1.5']]
    """
    rows = []
    for d in data.designs:
        ev = d.evaluation
        split = " / ".join(_fmt(ev.sets[s].V if s in ev.sets else None, ".1f")
                           for s in ("nom", "M1", "M2"))
        res = {r.box: r for r in box if r.design == d.name}

        def ratio(s):
            r = res.get(s)
            if r is None:
                return "\u2013"
            return "not analysed" if r.error is not None else _fmt(r.worst_ratio)

        m2 = res.get("M2")
        if m2 is None or m2.error is not None:
            margin = "\u2013"
        else:
            lin = m2.linear
            up = (_fmt(lin.margin_upper, ".3g") if lin.margin_upper is not None
                  else f"none up to x{lin.searched_scale:.3g}")
            margin = f"{_fmt(lin.margin_lower, '.3g', 'none')} / {up}"
        rows.append([d.name, _fmt(ev.V, ".1f", "unstable"), split, ratio("M1"), ratio("M2"),
                     margin])
    return rows


def verdict_section(data, box=()):
    """The verdict as a report section (id ``"verdict"``, shown after the introduction),
    with the pairs at a glance: V, its terms, the worst requirement ratio per box and the
    margin on M2."""
    from .html import Cell, Section, Table

    head = ["design", "V", "V_nom / V1 / V2", "worst ratio, M1", "worst ratio, M2",
            "margin on M2: lower / upper"]
    rows = [[Cell(c) for c in row] for row in summary_rows(data, box)]
    tables = [Table("summary", "The pairs at a glance", head, rows)] if box else []
    return Section("verdict", "Verdict", verdict_text(data, box), tables)
