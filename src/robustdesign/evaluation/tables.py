"""Plain-text tables of an :class:`~robustdesign.evaluation.evaluator.Evaluation`."""
from __future__ import annotations

from .metrics import unit
from .requirements import never_settled

__all__ = ["evaluation_table"]


def _fmt(x, width: int = 9) -> str:
    if isinstance(x, str):
        return f"{x:>{width}}"
    return f"{'-':>{width}}" if x is None else f"{x:>{width}.4g}"


def _windows(ev) -> dict:
    """Settling metric -> its window's length (s) (the value of "never settled")."""
    return getattr(ev, "windows", None) or {}


def _cost(x: float | None, width: int) -> str:
    """A cost, or "unstable" where a diverged run leaves none."""
    return f"{'unstable':>{width}}" if x is None else f"{x:>{width}.4g}"


def _formula(ev) -> str:
    """The cost formula, as the evaluator took it from the definition."""
    return ev.formula or "eq. 20"


def _controllers(ev) -> list[str]:
    """A line per linear controller: its order, and whether it is open-loop stable."""
    out = []
    for k, c in (getattr(ev, "controllers", None) or {}).items():
        n = c["unstable_poles"]
        state = ("open-loop stable" if not n else
                 f"open-loop UNSTABLE: {n} pole{'s' * (n > 1)} outside the unit circle "
                 f"(|z| up to {c['max_modulus']:.4f}; the loop is what must be stable)")
        out.append(f"  {k:<10} order {c['order']}, {state}")
    return (["controllers:"] + out) if out else []


def evaluation_table(ev) -> str:
    """Metrics per set (worst model named), costs, checks and requirements."""
    sets = [s for s in ("nom", "M1", "M2") if s in ev.sets]
    title = {"nom": "Mnom (C1)", "M1": "M1 worst (C2)", "M2": "M2 worst (C2)"}
    lines = [f"benchmark {ev.definition}: C1 = {ev.c1}, C2 = {ev.c2}"
             + ("  [quick: Mnom only]" if ev.quick else ""), ""]
    head = f"{'metric':<12}" + "".join(f"{title[s]:>24}" for s in sets)
    lines += [head, "-" * len(head)]
    order = next(iter(ev.models.values())).metrics
    names = list(order) if order else ["e1", "e2", "e3", "e4", "e5", "e6", "e7", "e8",
                                       "Ts1", "Ts2", "Ts3", "Ts4", "TNOISE", "TMAX", "TRMS"]
    windows = _windows(ev)
    never = False
    for k in names:
        row = f"{k + ' [' + unit(k) + ']':<12}"
        for s in sets:
            se = ev.sets[s]
            val = None if se.metrics is None else se.metrics[k]
            if k in windows and never_settled(val, windows[k]):
                val, never = "never", True
            who = "" if s == "nom" or se.worst_model is None else f" ({se.worst_model[k]})"
            row += f"{_fmt(val, 12) + who:>24}"
        lines.append(row)
    lines.append("-" * len(head))
    if never:
        lines.append("never: not settled within the event's window (the metric is the "
                     "window's length)")
    lines.append(f"{'V_set':<12}" + "".join(f"{_cost(ev.sets[s].V, 12):>24}" for s in sets))
    if not ev.quick:
        lines.append(f"{'V':<12}{_cost(ev.V, 12):>24}   ({_formula(ev)})")
    lines.append("")
    unstable = [k for k, m in ev.models.items() if not m.stable]
    lines.append(f"stability: {len(ev.models) - len(unstable)}/{len(ev.models)} models stable"
                 + (f" (unstable: {', '.join(unstable)})" if unstable else ""))
    for k, c in ev.checks.items():
        lines.append(f"  {k:<10} {'stable' if c.stable else 'UNSTABLE: ' + c.stability.reason()}")
    lines += _controllers(ev)
    lines.append("")
    if ev.met:
        lines.append("requirements: all met")
    else:
        lines.append(f"requirements: {len(ev.failures)} not met")
        lines += [f"  - {f}" for f in ev.failures]
    return "\n".join(lines)
