"""Robust tuning: the boxes' worst points as scenarios, in adversarial rounds.

The tuner's own adversarial loop, not the shared one of
:mod:`robustdesign.design.box`: its scenarios are nonlinear runs of the cost
and the requirements (settings: :class:`~robustdesign.evaluation.boxcheck.BoxSettings`,
over every box of the family), not closed-loop radii at a chosen order.

Part of :mod:`robustdesign.design.tune` (the problem and the penalty: its docstring).
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import Any, Callable

from ...benchmark import Benchmark, load_benchmark
from ..result import Check, Verification
from ..structures import Structure
from .objective import Scenario
from .search import TuneResult, tune


@dataclass(frozen=True)
class Round:
    """One round of :func:`tune_robust`.

    Attributes
    ----------
    index : int
        0 for the first tuning (on the scenarios given, usually none).
    scenarios : int
        Scenarios the round was tuned with.
    added : tuple of Scenario
        The points this round's box check found and the next round adds.
    cost : float or None
        ``beta_1 V_1 + beta_2 V_2`` of the round's controller on the listed models.
    met : bool
        The Evaluator's verdict on the listed models.
    checks : tuple of BoxResult
        The box check of the round's controller, one per box.
    evaluations : int
    seconds : float
    polish : bool
        A polishing round (:func:`tune_robust`'s ``polish``).
    """

    index: int
    scenarios: int
    added: tuple
    cost: float | None
    met: bool
    checks: tuple
    evaluations: int
    seconds: float
    polish: bool = False

    @property
    def holds(self) -> bool:
        """The box check found nothing beyond its margins on any box."""
        return all(c.within for c in self.checks)

    def line(self) -> str:
        """One line: round, scenarios, cost, the worst radius and ratio per box."""
        cost = "-" if self.cost is None else f"{self.cost:8.3f}"
        boxes = "  ".join(f"{c.box}: r {c.worst_radius:.6f} q {c.worst_ratio:.3f}"
                          + ("" if c.margin is None else
                             f" x{c.settings.stability_scale:g} r {c.margin_radius:.6f}")
                          for c in self.checks)
        return (f"{self.index:5d}{'p' if self.polish else ' '}{self.scenarios:9d}   {cost}  "
                f"{'met' if self.met else 'NOT met':7s}  {boxes}  "
                f"{'holds' if self.holds else f'+{len(self.added)} scenarios'}")


@dataclass(frozen=True, eq=False, kw_only=True)
class RobustTuneResult(TuneResult):
    """Outcome of :func:`tune_robust`: a holding round's :class:`TuneResult`, with the rounds.

    ``rounds`` records every round (scenarios, cost, box checks), ``chosen`` the
    index of the round returned (the last one that held), ``scenarios`` the
    scenarios it was tuned with, ``settings`` the box check's budget and margins
    (of the first box; ``box_settings``: per box name).
    """

    rounds: tuple = ()
    scenarios: tuple = ()
    settings: Any = None
    chosen: int = -1
    box_settings: Any = None

    @property
    def box_checks(self) -> tuple:
        """The box checks of the returned round (one
        :class:`~robustdesign.evaluation.boxcheck.BoxResult` per box); every one holds
        within the margins."""
        return self.rounds[self.chosen].checks

    def table(self) -> str:
        """The tuning summary, then one line per round."""
        head = (f"robust tuning, {len(self.rounds)} round(s), {len(self.scenarios)} box "
                f"scenarios; radius limit {self.settings.radius_limit:g}, requirement ratio "
                f"limit {self.settings.ratio_limit:g}")
        lines = [super().table(), head, "round  scenarios      cost  listed   box checks"]
        return "\n".join(lines + [r.line() for r in self.rounds]
                         + [f"returned: round {self.rounds[self.chosen].index}"])

    def verify(self, family) -> Verification:
        """The tuning checks, and the linearized loop of every scenario at every gear slope
        stable (the evaluator's exact sampled loop,
        :func:`robustdesign.evaluation.checks.linearized_radii`)."""
        from ...evaluation.checks import linearized_radii

        base = super().verify(family)
        bench = self.bench if self.bench is not None else load_benchmark()
        checks = list(base.checks)
        for sc in self.scenarios:
            r = max(radius for _, radius in linearized_radii(
                sc.plant(bench), self.controller, bench.h, delay=bench.control.delay_samples))
            checks.append(Check(f"scenario {sc.name}: closed-loop spectral radius", r, 1.0,
                                r < 1.0))
        return Verification(self.method, tuple(checks))


def restart(structure: Structure, x) -> Structure:
    """``structure`` with its parts' start values moved to the coordinates ``x``.

    Examples
    --------
    >>> from robustdesign.design.structures import pid_structure
    >>> s = pid_structure()
    >>> restart(s, s.x0 + 0.1).describe(restart(s, s.x0 + 0.1).x0)["PID.Kp"] > 100
    True
    """
    parts = tuple(p.moved(v) for p, v in zip(structure.parts, structure.values(x)))
    return Structure(parts, structure.h, structure.name)


def _scenarios_of(offenders, start: int) -> tuple:
    return tuple(Scenario.from_factors(
        f"{o.box} box {start + i + 1}" + (" (margin)" if o.linear_only else ""), o.box,
        o.factors, linear=o.linear_only) for i, o in enumerate(offenders))


def _settings_of(settings, names) -> dict:
    """One :class:`BoxSettings` per box name (``settings``: one for all, or a mapping);
    the radius and ratio limits must agree (the objective has one of each)."""
    out = dict(settings) if isinstance(settings, dict) else {n: settings for n in names}
    missing = [n for n in names if n not in out]
    if missing:
        raise ValueError(f"robust tuning: no box check settings for box {missing[0]!r}")
    if len({(s.radius_limit, s.ratio_limit) for s in out.values()}) > 1:
        raise ValueError("robust tuning: the boxes' settings share one radius limit and one "
                         "ratio limit")
    return {n: out[n] for n in names}


def tune_robust(structure: Structure, bench: Benchmark | None = None, *, rounds: int = 4,
                settings=None, add: int = 4, boxes=None, scenarios=(), prime: bool = False,
                round_budget: int | None = None, polish: tuple | None = None, seed: int = 1,
                progress: Callable[[str], None] | None = None,
                **options) -> RobustTuneResult:
    """Tune C2 on the benchmark cost subject to the requirements over the uncertainty boxes.

    Scenario tuning with adversarial augmentation: tune (:func:`tune`, the
    cost on the listed models, the requirements on them and on the scenarios);
    search every box for the result's worst cases
    (:func:`robustdesign.evaluation.boxcheck.check_box`); add up to ``add``
    points per box that break the margins (``settings.radius_limit``,
    ``settings.ratio_limit``) as scenarios; repeat from the last result until
    the search finds none.  A round ``k`` tunes with seed ``seed + k`` and
    starts where round ``k - 1`` ended, so the rounds are deterministic for a
    seed.

    Parameters
    ----------
    structure : Structure
        The parameterization and the start of the first round.
    bench : Benchmark, optional
    rounds : int
        Maximum number of tunings.
    settings : BoxSettings or dict, optional
        Budget and margins of the box check (default: 1024 samples, 16 runs,
        seed 0, no certificate, radius limit 0.9998, ratio limit 0.95), or
        one per box name (e.g. a stability margin on M2 only); they share
        one radius limit and one ratio limit.
    add : int
        Points added per box and round.
    boxes : sequence of str or UncertaintyBox, optional
        The boxes searched: set names of the definition's boxes (default: all
        of them) or boxes of your own, named "M1" or "M2" after the rule that
        judges them.
    scenarios : sequence of Scenario
        Scenarios of the first round.
    prime : bool
        Check the boxes at the start controller first and add what that finds
        to the first round's scenarios (one box check that usually saves a round).
    round_budget : int, optional
        Evaluations of the rounds after the first, which start from a
        controller near the optimum (default: ``options["budget"]``).
    polish : (int, float), optional
        ``(budget, sigma0)`` of one more search from the first result that
        holds, on its scenarios (the rounds before it start infeasible and
        need wide steps).  Its result is returned if its check holds; if not,
        its offending points are added and the polishing goes on while rounds
        are left; the last result that held is returned.
    seed : int
        Seed of the first round's CMA-ES.
    progress : callable, optional
        Called with one line of text per round.
    **options
        Passed to :func:`tune` (budget, sigma0, backend, partner, integrator, ...).

    Returns
    -------
    RobustTuneResult
        The last round that held on every box (its own check found no point
        breaking the margins).

    Raises
    ------
    DesignError
        When no round held (the rounds are in the error's ``rounds`` attribute).

    Examples
    --------
    >>> from robustdesign.design.structures import pid_structure
    >>> from robustdesign.evaluation.boxcheck import BoxSettings
    >>> ref = load_benchmark().reference_controller
    >>> s = pid_structure(ref.Kp, ref.Ki, ref.Kd, ref.Tf)
    >>> tune_robust(s, rounds=1, budget=6, popsize=6, backend="serial", callback=None,
    ...             settings=BoxSettings(samples=4, runs=1, max_corners=0, certify=False,
    ...                                  margins=False, local_starts=1, local_iterations=1))
    Traceback (most recent call last):
    ...
    robustdesign.design.result.DesignError: robust tuning: after 1 round(s) the box search still finds 8 point(s) breaking the margins, e.g. M1: settling: Ts1 = 3.668 s >= 3 s (band 0.1 mm)
    """
    from ...analysis.uncertainty import UncertaintyBox
    from ...evaluation.boxcheck import BoxSettings

    bench = bench if bench is not None else load_benchmark()
    settings = settings if settings is not None else BoxSettings(
        samples=1024, runs=16, certify=False, margins=False, radius_limit=0.9998,
        ratio_limit=0.95)
    boxes = tuple(boxes) if boxes is not None else tuple(bench.uncertainty)
    box_of = {b.name: b for b in (UncertaintyBox.from_benchmark(bench, b)
                                  if isinstance(b, str) else b for b in boxes)}
    per_box = _settings_of(settings, tuple(box_of))
    settings = next(iter(per_box.values()))
    scen, history, start = tuple(scenarios), [], structure
    say = progress or (lambda text: None)
    if prime:
        checks = _box_checks(structure.controller(structure.x0), box_of, per_box, add)
        found = [o for c in checks for o in c.offending(add)]
        scen += _scenarios_of(found, len(scen))
        say(f"prime: the start's box check adds {len(found)} scenarios")
    polishing, holding = False, None
    for k in range(rounds):
        t0 = time.perf_counter()
        if polishing:
            options = {**options, "budget": polish[0], "sigma0": polish[1]}
        elif k and round_budget is not None:
            options = {**options, "budget": round_budget}
        res = tune(start, "C2", bench, seed=seed + k, scenarios=scen,
                   radius_limit=settings.radius_limit,
                   scenario_margin=1.0 - settings.ratio_limit, **options)
        checks = _box_checks(res.controller, box_of, per_box, add)
        found = [o for c in checks if not c.within for o in c.offending(add)]
        added = _scenarios_of(found, len(scen))
        history.append(Round(k, len(scen), added, res.score.cost, res.met, checks,
                             res.evaluations, time.perf_counter() - t0, polishing))
        say(history[-1].line())
        if history[-1].holds:
            holding = (res, scen, k)
            if polish is None or polishing:
                break
            polishing = True            # once: from the holding result, a finer search
        else:
            scen += added
        start = restart(structure, res.x)
    if holding is not None:
        res, scen, k = holding
        return RobustTuneResult(**{f.name: getattr(res, f.name) for f in
                                   dataclasses.fields(TuneResult)},
                                rounds=tuple(history), scenarios=scen, settings=settings,
                                chosen=k, box_settings=per_box)
    raise _not_held(history, rounds, add)


def _box_checks(ctrl, box_of: dict, settings: dict, add: int) -> tuple:
    """``check_box`` of ``ctrl`` on every box (by its set's rule and with its settings),
    keeping ``add`` offenders."""
    from ...evaluation.boxcheck import check_box

    return tuple(check_box(ctrl, box, name, settings[name], offenders=add)
                 for name, box in box_of.items())


def _not_held(history: list, rounds: int, add: int):
    """The :class:`DesignError` of a robust tuning whose rounds never held (``.rounds``)."""
    from ..result import DesignError

    last = history[-1]
    example = next(o for c in last.checks for o in c.offending(add))
    err = DesignError(f"robust tuning: after {rounds} round(s) the box search still finds "
                      f"{len(last.added)} point(s) breaking the margins, e.g. "
                      f"{example.box}: {example.why}")
    err.rounds = tuple(history)
    return err
