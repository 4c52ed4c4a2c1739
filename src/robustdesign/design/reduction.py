"""Choosing a design's order: the lowest one that keeps every promise.

A design of full order ``N`` is reduced by balanced truncation to orders
``n < N`` (each method's ``order=`` argument); the chosen order is the lowest
whose controller still stabilizes every member of the family, keeps the
worst sensitivity peak within a slack of the full order's, and passes a
caller's test (typically the benchmark evaluator's verdict).
"""
from __future__ import annotations

import math
from typing import Callable

from ..analysis.family import PlantFamily
from ..analysis.margins import margins
from ..controller import DiscreteController
from .method import target_members
from .result import DesignResult

__all__ = ["worst_ms", "lowest_order", "evaluate_target", "requirements_met", "cost_acceptance",
           "reduce_to_requirements"]

#: A controller pole this close to the unit circle (or outside) counts as on it: the
#: truncation keeps such poles as they are (integrators, their rounding included).
UNIT_CIRCLE_TOL = 1e-9


def worst_ms(ctrl: DiscreteController, members: PlantFamily) -> float:
    """The largest peak of ``|S|`` over the members (``analysis.margins``).

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> fam = PlantFamily.from_benchmark(sets=("nom",)).k1_extremes()
    >>> round(worst_ms(reference_pid(), fam), 2)
    3.94
    """
    return margins(ctrl, PlantFamily(members), check=False).worst()["ms"][0]


def lowest_order(make: Callable[[int], DesignResult], full: DesignResult,
                 members: PlantFamily, accept: Callable[[DiscreteController], bool],
                 ms_slack: float = 1.1) -> DesignResult:
    """The lowest-order reduction of ``full`` that keeps every promise.

    Parameters
    ----------
    make : callable
        ``make(n)`` designs again and truncates to order ``n``.
    full : DesignResult
        The full-order design.
    members : PlantFamily
        The loops the controller must stabilize.
    accept : callable
        ``accept(controller)``: the final test (e.g. every benchmark
        requirement met on the evaluator).
    ms_slack : float
        The reduced controller's worst ``Ms`` may exceed the full order's by
        this factor at most.

    Returns
    -------
    DesignResult
        The first accepted order from ``max(1, unstable poles)`` up, or ``full``.

    Examples
    --------
    A design that cannot be reduced returns itself:

    >>> from robustdesign import reference_pid
    >>> full = DesignResult("pid", reference_pid())
    >>> fam = PlantFamily.from_benchmark(sets=("nom",)).k1_extremes()
    >>> lowest_order(lambda n: full, full, fam, accept=lambda c: False) is full
    True
    """
    # the truncation keeps poles on or outside the unit circle as they are
    n_unstable = int(sum(abs(full.controller.poles()) >= 1 - UNIT_CIRCLE_TOL))
    ms_full = worst_ms(full.controller, members)
    for n in range(max(n_unstable, 1), full.controller.order):
        res = make(n)
        if any(abs(m.closed_loop_poles(res.controller)).max() >= 1 for m in members):
            continue
        if worst_ms(res.controller, members) > ms_slack * ms_full:
            continue
        if accept(res.controller):
            return res
    return full


def evaluate_target(evaluator, target: str, ctrl: DiscreteController,
                    chosen: dict[str, DiscreteController]):
    """``(evaluation, cost)``: C1 alone (``quick``), or C2 with the chosen C1.

    ``cost`` is the target's share of V
    (:func:`robustdesign.evaluation.requirements.target_cost`: ``V_nom``, or
    ``beta_1 V1 + beta_2 V2``), None when a model of its sets is unstable.

    Examples
    --------
    >>> from robustdesign import Evaluator, reference_pid
    >>> ev, cost = evaluate_target(Evaluator(keep_signals=False), "C1", reference_pid(), {})
    >>> ev.met, round(cost, 2)       # the reference PID scores V_nom = 100
    (False, 100.0)
    """
    from ..evaluation.requirements import target_cost, target_sets

    ev = (evaluator.evaluate(ctrl, quick=True) if target == "C1"
          else evaluator.evaluate(chosen["C1"], ctrl))
    V = {s: ev.sets[s].V for s in target_sets(target)}
    if any(v is None for v in V.values()):
        return ev, None
    return ev, float(target_cost(evaluator.bench, target, V))


def requirements_met(evaluator, target: str, ctrl: DiscreteController,
                     chosen: dict[str, DiscreteController]) -> bool:
    """Every requirement met: C1 alone (``quick``), or C2 with the chosen C1.

    Examples
    --------
    >>> from robustdesign import Evaluator, reference_pid
    >>> requirements_met(Evaluator(keep_signals=False), "C1", reference_pid(), {})
    False
    """
    return evaluate_target(evaluator, target, ctrl, chosen)[0].met


def cost_acceptance(evaluator, target: str, full: DiscreteController,
                    chosen: dict[str, DiscreteController], cost_slack: float | None = None):
    """``accept(ctrl)`` for :func:`lowest_order`: every requirement met and, with
    ``cost_slack``, the target's cost (:func:`evaluate_target`) within
    ``cost_slack`` of the full-order controller ``full``'s.

    Examples
    --------
    >>> from robustdesign import Evaluator, reference_pid
    >>> ok = cost_acceptance(Evaluator(keep_signals=False), "C1", reference_pid(), {}, 0.5)
    >>> ok(reference_pid())          # within the slack, but not every requirement met
    False
    """
    if cost_slack is None:
        return lambda ctrl: requirements_met(evaluator, target, ctrl, chosen)
    cost = evaluate_target(evaluator, target, full, chosen)[1]
    limit = (math.inf if cost is None else cost) + cost_slack

    def accept(ctrl):
        ev, cost = evaluate_target(evaluator, target, ctrl, chosen)
        return ev.met and cost is not None and cost <= limit

    return accept


def reduce_to_requirements(make: Callable[[int | None], DesignResult], family: PlantFamily,
                           target: str, partner: DesignResult | None = None, bench=None,
                           progress: Callable[[str], None] | None = None,
                           cost_slack: float | None = None) -> DesignResult:
    """Design at full order, then the lowest order meeting every requirement.

    ``make(None)`` is the full-order design, ``make(n)`` its truncation to
    order ``n``; the reduction must stabilize the target's members of
    ``family`` (Mnom's for C1, all for C2), keep the worst Ms within 10 % and
    meet every requirement on the evaluator (C2 judged with ``partner``'s
    controller as C1), and with ``cost_slack`` keep the target's cost within
    that of the full order's: :func:`lowest_order` with :func:`cost_acceptance`.
    """
    from ..evaluation import Evaluator

    full = make(None)
    if progress:
        progress(str(full))
    evaluator = Evaluator(bench, keep_signals=False)
    chosen = {} if partner is None else {"C1": partner.controller}
    accept = cost_acceptance(evaluator, target, full.controller, chosen, cost_slack)
    res = lowest_order(make, full, target_members(family, target), accept=accept)
    if progress:
        slack = "" if cost_slack is None else f", cost within {cost_slack} of the full order's"
        progress(f"{target}: order {res.controller.order} (full {full.controller.order}{slack})")
    return res
