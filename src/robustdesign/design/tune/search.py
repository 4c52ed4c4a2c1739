"""The CMA-ES search of :func:`tune`, its progress reporter and its result.

Part of :mod:`robustdesign.design.tune` (the problem and the penalty: its docstring).
"""
from __future__ import annotations

import logging
import math
import sys
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ..._tolerances import TINY
from ...benchmark import Benchmark, load_benchmark
from ...controller import DiscreteController
from ...evaluation import Evaluation, Evaluator
from ...evaluation.requirements import target_cost, target_sets
from ...parallel import Backend, get_backend
from ..result import Check, DesignBound, DesignResult, Verification, stability_checks
from ..structures import Structure
from .objective import Score, TuningObjective


#: ``verify``: the Evaluator's cost of the shipped controller agrees with the claimed one
#: to this (relative; the same simulation, rerun).
CLAIM_RTOL = 1e-6

#: Logger of the tuner: one INFO record per generation, one at the end.
log = logging.getLogger("robustdesign.tune")


@dataclass(frozen=True)
class Generation:
    """Progress after one CMA-ES generation.

    ``best_f`` and ``best_cost`` are the best so far (penalized objective, and
    cost of a candidate meeting every requirement); ``generation_best`` the
    best objective within this generation; ``feasible`` how many of this
    generation's candidates met every requirement.
    """

    generation: int
    evaluations: int
    runs: int
    elapsed: float
    best_f: float
    best_cost: float | None
    feasible: int
    sigma: float
    generation_best: float

    @property
    def rate(self) -> float:
        """Candidate evaluations per second so far."""
        return self.evaluations / self.elapsed if self.elapsed > 0 else math.nan


class Progress:
    """The tuner's default report: one updating line on a terminal, ``logging`` records.

    Each generation is logged at INFO on ``robustdesign.tune`` (silent unless
    logging is configured, e.g. ``logging.basicConfig(level=logging.INFO)``);
    when ``stream`` is a terminal a one-line bar is redrawn in place.  At the
    end one summary line is written (and logged).

    Examples
    --------
    >>> import io
    >>> from robustdesign.design.structures import pid_structure
    >>> out = io.StringIO()
    >>> res = tune(pid_structure(), budget=12, popsize=6, backend="serial",
    ...            callback=Progress(out, bar=False))
    >>> out.getvalue().count(chr(10)), out.getvalue().startswith("tune C1: 2 generations")
    (1, True)
    """

    def __init__(self, stream=None, bar: bool | None = None):
        self.stream = sys.stderr if stream is None else stream
        self.bar = (getattr(self.stream, "isatty", lambda: False)()
                    if bar is None else bar)
        self.budget = None

    def __call__(self, g: "Generation") -> None:
        best = "none feasible yet" if g.best_cost is None else f"best V {g.best_cost:.3f}"
        text = (f"gen {g.generation}  evals {g.evaluations}"
                + (f"/{self.budget}" if self.budget else "")
                + f"  {g.rate:.1f} evals/s  {best}  sigma {g.sigma:.3g}")
        log.info(text)
        if self.bar:
            self.stream.write("\r" + text[:100].ljust(100))
            self.stream.flush()

    def finish(self, res: "TuneResult") -> None:
        """The summary line after the last generation."""
        cost = res.score.cost
        text = (f"tune {res.target}: {len(res.history)} generations, {res.evaluations} "
                f"evaluations in {res.wall_time:.1f} s; "
                + ("no feasible candidate" if cost is None else f"V = {cost:.3f}")
                + f", requirements {'met' if res.evaluation.met else 'NOT met'}")
        log.info(text)
        self.stream.write(("\r" + " " * 100 + "\r" if self.bar else "") + text + "\n")
        self.stream.flush()


@dataclass(frozen=True, eq=False, kw_only=True)
class TuneResult(DesignResult):
    """Outcome of :func:`tune` (a :class:`~robustdesign.design.result.DesignResult`).

    Attributes
    ----------
    controller : DiscreteController
        The tuned controller (the best candidate the Evaluator confirms).
    x : ndarray
        Its coordinates in ``structure``.
    score : Score
        The objective's verdict on it.
    evaluation : Evaluation
        The independent Evaluator's verdict (Mnom quick run for C1; the pair
        ``(partner, controller)`` for C2).
    history : list of Generation
        One record per generation.
    evaluations, runs : int
        Candidates scored and simulations made.
    wall_time : float
        Seconds spent in the optimization loop.
    partner : DiscreteController or None
        The C1 a C2 was judged with.
    bench : Benchmark or None
        The definition it was tuned on.
    """

    target: str
    structure: Structure
    x: np.ndarray
    score: Score
    evaluation: Evaluation
    history: list[Generation]
    evaluations: int
    runs: int
    wall_time: float
    seed: int
    backend: str
    workers: int
    stop: dict = field(default_factory=dict)
    partner: DiscreteController | None = None
    bench: Benchmark | None = None

    @property
    def bound(self) -> DesignBound:
        """The tuned cost (the objective's figure, re-judged by the Evaluator)."""
        return DesignBound("cost", float(self.cost), "V_nom (C1) or beta_1 V_1 + beta_2 V_2 "
                           "(C2) of the tuned controller on the benchmark's simulation")

    def verify(self, family) -> Verification:
        """A fresh :class:`~robustdesign.evaluation.Evaluator` run: its cost equals the
        claimed one (relative 1e-6) and its verdict the claimed ``met``; the
        linearized loops stable on ``designed_for``.
        """
        bench = self.bench if self.bench is not None else load_benchmark()
        ev = _judge(self.controller, self.target, self.partner,
                    Evaluator(bench, keep_signals=False))
        V = {k: ev.sets[k].V for k in target_sets(self.target)}
        if any(v is None for v in V.values()):          # a run diverged: no cost
            rel = math.inf
        else:
            rel = abs(target_cost(bench, self.target, V) - self.cost) / max(abs(self.cost),
                                                                            TINY)
        claimed = bool(self.info.get("met", self.met))
        checks = [Check("Evaluator cost vs claimed (relative difference)", rel, CLAIM_RTOL,
                        rel <= CLAIM_RTOL),
                  Check("Evaluator verdict 'met' vs claimed", float(ev.met), float(claimed),
                        ev.met == claimed)]
        checks += stability_checks(self.controller, family, self.designed_for)
        return Verification(self.method, tuple(checks))

    @property
    def met(self) -> bool:
        """The Evaluator's verdict: every requirement holds."""
        return self.evaluation.met

    @property
    def cost(self) -> float:
        """The tuned cost: V_nom (C1) or beta_1 V_1 + beta_2 V_2 (C2)."""
        return self.score.cost

    def parameters(self) -> dict[str, float]:
        """Physical values of the tuned parameters."""
        return self.structure.describe(self.x)

    def table(self) -> str:
        """Summary: cost, sets, requirement status, budget and the parameters."""
        lines = [f"direct tuning of {self.target} ({self.controller.name}): "
                 f"{self.structure.name}, order "
                 f"{self.structure.order}, {self.structure.n_params} parameters",
                 f"  cost            {self.cost:10.3f}   "
                 + "  ".join(f"V_{k} = {v:.3f}" for k, v in self.score.sets.items()),
                 f"  requirements    {'met' if self.met else 'NOT met'} (Evaluator)",
                 f"  evaluations     {self.evaluations:10d}   simulations {self.runs}",
                 f"  wall time       {self.wall_time:10.1f} s  ({self.backend}, "
                 f"{self.workers} worker(s), seed {self.seed})",
                 f"  generations     {len(self.history):10d}   stop: "
                 + ", ".join(f"{k}" for k in self.stop)]
        lines += [f"  {k:<16s}{v:12.5g}" for k, v in self.parameters().items()]
        lines += [f"  - {f}" for f in self.evaluation.failures]
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.table()

    def plot(self, **kwargs):
        """Convergence figure (see :func:`robustdesign.plotting.plot_convergence`)."""
        from ...plotting.tune import plot_convergence

        return plot_convergence(self, **kwargs)


def _judge(c: DiscreteController, target: str, partner, evaluator: Evaluator) -> Evaluation:
    if target == "C1":
        return evaluator.evaluate(c, quick=True)
    return evaluator.evaluate(c if partner is None else partner, c)


def tune(structure: Structure, target: str = "C1", bench: Benchmark | None = None, *,
         budget: int = 1000, popsize: int | None = None, sigma0: float = 0.1,
         seed: int = 1, backend: str | Backend = "local", workers: int | None = None,
         address: Any = None, partner: DiscreteController | None = None,
         callback: Callable[[Generation], None] | None | str = "auto",
         margin: float = 0.0, tolx: float = 1e-3, verify: int = 10,
         integrator: str = "exact", scenarios=(), radius_limit: float = 1.0,
         scenario_margin: float = 0.0, divergence: str = "graded") -> TuneResult:
    """Tune ``structure`` on the benchmark cost by CMA-ES (module docstring).

    Parameters
    ----------
    structure : Structure
        The parameterization; the search starts at ``structure.x0``.
    target : {"C1", "C2"}
        Nominal (V_nom on Mnom) or robust (beta_1 V_1 + beta_2 V_2 on M1, M2).
    bench : Benchmark, optional
        The definition (default: the shipped one).
    budget : int
        Maximum number of candidate evaluations, the start point included (it
        is scored first, so a feasible start is never lost).
    popsize : int, optional
        CMA-ES population (default: ``4 + 3 ln n``).
    sigma0 : float
        Initial step size in decades.
    seed : int
        Seed of CMA-ES; the run is reproducible for a given seed.
    backend, workers, address
        Where candidates are scored: ``"local"`` (process pool), ``"serial"``,
        ``"dask"`` (with a scheduler ``address`` or a cluster), or a
        :class:`~robustdesign.parallel.Backend` (left open).
    partner : DiscreteController, optional
        For C2: the C1 it is judged with by the Evaluator (default: itself).
    callback : callable, "auto" or None
        Called with a :class:`Generation` after each generation; "auto" is a
        :class:`Progress` on stderr (a one-line bar on a terminal, a summary
        line at the end, ``logging`` records on ``robustdesign.tune``); a
        callable's ``finish(result)``, if it has one, is called at the end.
    margin : float
        Relative margin on the settling and TNOISE limits inside the objective.
    tolx : float
        Stop once CMA-ES's steps in every coordinate fall below this (decades;
        1e-3 is a 0.23 % change of a physical value).
    verify : int
        How many of the best feasible candidates to re-judge, best first, until
        the Evaluator confirms one.
    integrator : {"exact", "rk4"}
        The plant integrator of the candidates' simulations
        (:class:`TuningObjective`); the confirming Evaluator uses its default.
    scenarios, radius_limit, scenario_margin
        Box models the candidates must also meet their set's requirements on,
        and the spectral-radius and requirement margins asked of them
        (:class:`TuningObjective`; :func:`tune_robust` finds them).
    divergence : {"graded", "order"}
        The penalty of diverged runs (:meth:`TuningObjective._judge`).

    Examples
    --------
    >>> from robustdesign.design.structures import pid_structure
    >>> res = tune(pid_structure(), "C1", budget=12, popsize=6, backend="serial",
    ...            callback=None)
    >>> res.evaluations, len(res.history)
    (12, 2)
    """
    bench = bench if bench is not None else load_benchmark()
    if callback == "auto":
        callback = Progress()
    if isinstance(callback, Progress):
        callback.budget = budget
    objective = TuningObjective(structure, target, bench, margin, integrator, scenarios,
                                radius_limit, scenario_margin, divergence)
    es = cma_strategy(structure, sigma0, seed, budget, popsize, tolx)
    pool = get_backend(backend, workers, address)
    kind, n_workers = pool.kind, pool.workers
    search = _Search(objective, pool, verify)
    try:
        search.score([structure.x0])          # the start first: a feasible start is kept
        run_generations(es, budget, search.evaluations, search.score, lambda s: s.f,
                        lambda X, scores: search.record(scores, float(es.sigma), callback))
    finally:
        if pool is not backend:
            pool.close()
    x, s, c, ev = search.confirm(Evaluator(bench, keep_signals=False), partner)
    info = {"target": target, "order": structure.order, "cost": s.cost,
            **{f"V_{k}": v for k, v in s.sets.items()}, "met": ev.met,
            "evaluations": search.evaluations, "wall_time": search.elapsed}
    res = TuneResult(method="tune", controller=c, info=info, target=target,
                     structure=structure, x=x, score=s, evaluation=ev,
                     history=search.history, evaluations=search.evaluations,
                     runs=search.runs, wall_time=search.elapsed, seed=seed, backend=kind,
                     workers=n_workers, stop=dict(es.stop()) or {"budget": budget},
                     partner=partner, bench=bench)
    if callable(getattr(callback, "finish", None)):
        callback.finish(res)
    return res


def cma_strategy(structure: Structure, sigma0: float, seed: int, budget: int,
                 popsize: int | None = None, tolx: float | None = None):
    """The tuners' seeded CMA-ES (the ``cma`` package; Hansen, arXiv:1604.00772): the log10
    coordinates of ``structure`` from its start, within its bounds, ``budget`` evaluations
    at most; ``popsize`` and ``tolx`` the package's defaults when None.

    Examples
    --------
    >>> from robustdesign.design.structures import pid_structure
    >>> es = cma_strategy(pid_structure(), 0.1, 1, 12, popsize=6)
    >>> es.popsize, len(es.ask())
    (6, 6)
    """
    import cma

    lo, hi = structure.bounds
    opts = {"seed": seed, "bounds": [lo.tolist(), hi.tolist()], "verbose": -9,
            "maxfevals": budget}
    if tolx is not None:
        opts["tolx"] = tolx
    if popsize:
        opts["popsize"] = popsize
    return cma.CMAEvolutionStrategy(structure.x0.tolist(), sigma0, opts)


def run_generations(es, budget: int, done: int, score: Callable, fitness: Callable,
                    after: Callable | None = None) -> int:
    """CMA-ES generations until ``es`` stops or ``budget`` evaluations are spent (``done`` of
    them already): each asks (cut to the budget left), scores (``score(X)`` -> results),
    tells the fitnesses (``fitness(result)``) of a whole generation only (a generation cut
    by the budget is not told) and calls ``after(X, results)``.  Returns the evaluations.

    Examples
    --------
    >>> from robustdesign.design.structures import pid_structure
    >>> es = cma_strategy(pid_structure(), 0.1, 1, 10, popsize=4)
    >>> run_generations(es, 10, 1, lambda X: [float(sum(x)) for x in X], lambda f: f)
    10
    """
    while not es.stop() and done < budget:
        X = es.ask()[:budget - done]
        results = score(X)
        done += len(X)
        if len(X) == es.popsize:
            es.tell(X, [fitness(r) for r in results])
        if after is not None:
            after(X, results)
    return done


class _Search:
    """Book-keeping of a run: counts, best candidates, history, the final check."""

    def __init__(self, objective: TuningObjective, pool: Backend, verify: int):
        self.objective, self.pool, self.verify = objective, pool, verify
        self.evaluations = self.runs = 0
        self.best: tuple[float, np.ndarray, Score] | None = None
        self.elite: list[tuple[float, int, np.ndarray, Score]] = []   # feasible, by cost
        self.history: list[Generation] = []
        self.t0 = time.perf_counter()
        self.elapsed = 0.0

    def score(self, X) -> list[Score]:
        """Score candidates on the backend, in order, and keep the best ones."""
        X = [np.asarray(x, dtype=float) for x in X]
        scores = self.pool.map_batches(self.objective.batch, X)
        for x, s in zip(X, scores):
            if self.best is None or s.f < self.best[0]:
                self.best = (s.f, x, s)
            if s.feasible:
                self.elite.append((s.cost, self.evaluations, x, s))
            self.evaluations += 1
            self.runs += s.runs
        self.elite = sorted(self.elite, key=lambda e: (e[0], e[1]))[:self.verify]
        self.elapsed = time.perf_counter() - self.t0
        return scores

    def record(self, scores: list[Score], sigma: float, callback) -> None:
        """Append a :class:`Generation` and report it."""
        g = Generation(len(self.history) + 1, self.evaluations, self.runs, self.elapsed,
                       self.best[0], self.elite[0][0] if self.elite else None,
                       sum(s.feasible for s in scores), sigma, min(s.f for s in scores))
        self.history.append(g)
        if callback:
            callback(g)

    def confirm(self, evaluator: Evaluator, partner):
        """The best feasible candidate the Evaluator confirms, else the best one."""
        tried = []
        for _, _, x, s in self.elite:
            c = self.objective.controller(x)
            ev = _judge(c, self.objective.target, partner, evaluator)
            if ev.met:
                return x, s, c, ev
            tried.append((x, s, c, ev))
        if tried:
            return tried[0]
        _, x, s = self.best
        c = self.objective.controller(x)
        return x, s, c, _judge(c, self.objective.target, partner, evaluator)
