"""Direct tuning: fixed-structure controllers optimized on the benchmark cost V.

The problem (paper, section 7, eq. 17-20; BENCHMARK.md "Cost" and
"Requirements") for a structure ``x -> C_x`` (:mod:`.structures`)::

    C1:  minimize V_nom(C_x)                         subject to  g(x) <= 0 on Mnom
    C2:  minimize beta_1 V_1(C_x) + beta_2 V_2(C_x)  subject to  g(x) <= 0 on M1, M2

with ``g`` every requirement: settling times below their limit, TNOISE below
5 Nm, stability of every run and of the linearized loop at every gear slope,
and stability on Mnom with the loop gain x2.5 and with the 4-sample delay.

The optimizer is CMA-ES (Hansen, "The CMA Evolution Strategy: A Tutorial",
arXiv:1604.00772; the ``cma`` package) on the log10 coordinates of the
structure, with the requirements as a graded penalty (a "death penalty" with
a slope, so that infeasible candidates still rank by how far they are off)::

    f(x) = J(x)                                    all requirements met
         = J(x) + w * sum_i max(0, g_i(x))         settling / TNOISE violated, or
                                                   a run rings (a limit cycle counts 1)
         = F_SIM + ...                             a run diverged
         = F_LIN + ...                             linearized loop unstable

Each candidate is first screened on the linearized loops (every model of its
runs and Mnom, at every gear slope, and the gain and delay tests) - cheap
eigenvalues - and simulated only when that screen passes.  Candidates are scored in
batches (their runs simulated together, :meth:`TuningObjective.batch`) by a
:mod:`robustdesign.parallel` backend and handed back to CMA-ES in index
order, so a seed gives the same run on every backend, worker count and batch.  The
controller returned is re-judged by the independent
:class:`~robustdesign.evaluation.Evaluator`; ``result.met`` is its verdict.
"""
from __future__ import annotations

import hashlib
import logging
import math
import pickle
import sys
import dataclasses
import threading
import time
from dataclasses import dataclass, field, replace
from typing import Any, Callable

import numpy as np

from ..analysis.discrete import closed_loop_matrix, spectral_radius, zoh
from ..benchmark import Benchmark, load_benchmark
from ..controller import ControllerError, DiscreteController
from ..evaluation import Evaluation, Evaluator
from ..evaluation.metrics import compute_metrics, has_limit_cycle, set_cost, worst_metrics
from ..evaluation.requirements import (settle_band, stability_tests, target_cost, target_sets,
                                       violation)
from ..parallel import Backend, get_backend
from ..simulate import Run, Simulator
from ..threads import one_blas_thread
from .method import Method, target_members
from .reproduce import Reproducibility
from .result import Check, DesignBound, DesignResult, Verification, stability_checks
from .structures import PID, Biquad, Structure, pid_structure

__all__ = ["Score", "Scenario", "Round", "RobustTuneResult", "tune_robust", "restart", "TuningObjective", "Generation", "TuneResult", "tune",
           "Progress", "TunedDesign", "design_tuned", "METHOD"]

#: Logger of the tuner: one INFO record per generation, one at the end.
log = logging.getLogger("robustdesign.tune")

#: Offset of candidates whose linearized loop is unstable somewhere.
F_LINEAR = 1e6
#: Offset of candidates with a diverged simulation.
F_SIMULATION = 1e4
#: Penalty per unit of relative requirement violation (V points).
W_VIOLATION = 200.0


@dataclass(frozen=True)
class Score:
    """The objective's verdict on one candidate.

    Attributes
    ----------
    f : float
        The penalized objective handed to CMA-ES.
    cost : float or None
        ``V_nom`` (C1) or ``beta_1 V_1 + beta_2 V_2`` (C2); None if not simulated.
    sets : dict
        ``V_set`` per model set ("nom" or "M1", "M2") when simulated.
    violation : float
        Sum of relative violations of the settling and TNOISE limits.
    radius : float
        Largest closed-loop pole modulus over the screened linear loops.
    stage : str
        "linear" (rejected by the screen), "unstable" (a run diverged) or
        "simulated" (a ringing run counts as a violation of 1).
    runs : int
        Simulations made.
    """

    f: float
    cost: float | None
    sets: dict
    violation: float
    radius: float
    stage: str
    runs: int

    @property
    def feasible(self) -> bool:
        """True when every requirement held in this objective's judgement."""
        return self.stage == "simulated" and self.violation == 0.0


@dataclass(frozen=True)
class Scenario:
    """A model of an uncertainty box the tuned controller must meet its set's rules on.

    Scenarios add constraints, not cost: the benchmark's cost stays on the
    listed models (paper, eq. 18-20), a scenario's run must be stable at every
    gear slope (linearized loop with a spectral radius below the objective's
    ``radius_limit``; finite run, no limit cycle), settle within its set's
    band and time and keep TNOISE below the limit.

    Attributes
    ----------
    name : str
        The model's name in the simulator (unique among the scenarios).
    set : {"M1", "M2"}
        Whose band and settling rule apply.
    factors : tuple of (str, float)
        All twelve factors on the nominal (``model_sets.csv`` names).

    Examples
    --------
    >>> s = Scenario.from_factors("M2 box 1", "M2", {"k1": 1.3, "d1": 0.5})
    >>> s.plant().gear.k1_high / Scenario.from_factors("n", "M1", {}).plant().gear.k1_high
    1.3
    """

    name: str
    set: str
    factors: tuple

    @classmethod
    def from_factors(cls, name: str, set: str, factors: dict) -> "Scenario":
        """A scenario from the factors that differ from 1 (the others are 1)."""
        from ..benchmark.definition import FACTOR_FIELDS

        unknown = sorted(k for k in factors if k not in FACTOR_FIELDS)
        if unknown:
            raise ValueError(f"unknown factor(s) {', '.join(unknown)}; factors are "
                             f"{', '.join(FACTOR_FIELDS)}")
        if set not in ("M1", "M2"):
            raise ValueError(f"a scenario is judged by the rule of 'M1' or 'M2', got {set!r}")
        full = {k: float(factors.get(k, 1.0)) for k in FACTOR_FIELDS}
        return cls(name, set, tuple(full.items()))

    def plant(self, bench: Benchmark | None = None):
        """The nonlinear model (:meth:`robustdesign.plant.Plant.from_factors`)."""
        from ..plant import Plant

        bench = bench if bench is not None else load_benchmark()
        return Plant.from_factors(bench, self.name, dict(self.factors))


_CACHE: dict[tuple, Any] = {}
_LOCK = threading.Lock()


def _key(bench: Benchmark) -> str:
    return hashlib.sha1(pickle.dumps(bench)).hexdigest()


class TuningObjective:
    """``x -> Score`` for one structure and one target ("C1" or "C2").

    Picklable and cheap to send: the simulator and the sampled linear models
    are built once per worker process and cached there.

    Parameters
    ----------
    structure : Structure
        Coordinates to controller.
    target : {"C1", "C2"}
        C1 is scored on Mnom, C2 on M1 and M2 (both with the Mnom gain/delay tests).
    bench : Benchmark, optional
        The definition (default: the shipped one).
    margin : float
        Extra relative margin on the settling and TNOISE limits (0: the limits).
    integrator : {"exact", "rk4"}
        The simulator's plant integrator (``"rk4"``: the reference, for comparisons).
    scenarios : sequence of Scenario
        Extra models (points of an uncertainty box) that must meet their set's
        requirements; C2 only.  They add runs and constraints, not cost.
    radius_limit : float
        A scenario whose linearized loop has a spectral radius in
        ``[radius_limit, 1)`` at some gear slope counts as a violation of
        ``(r - radius_limit) / (1 - radius_limit)``; 1.0: none.
    scenario_margin : float
        Relative margin on the settling and TNOISE limits of the scenarios
        (``margin`` is that of the listed models).
    divergence : {"graded", "order"}
        How diverged runs are penalized (:meth:`_judge`).

    Examples
    --------
    >>> from robustdesign.design.structures import pid_structure
    >>> obj = TuningObjective(pid_structure(), "C1")
    >>> s = obj(obj.structure.x0)
    >>> round(s.cost, 1), s.feasible, s.runs
    (100.0, False, 3)
    """

    def __init__(self, structure: Structure, target: str = "C1",
                 bench: Benchmark | None = None, margin: float = 0.0,
                 integrator: str = "exact", scenarios=(), radius_limit: float = 1.0,
                 scenario_margin: float = 0.0, divergence: str = "graded"):
        if divergence not in ("graded", "order"):
            raise ValueError(f"divergence must be 'graded' or 'order', got {divergence!r}")
        self.divergence = divergence
        if target not in ("C1", "C2"):
            raise ValueError(f"target must be 'C1' or 'C2', got {target!r}")
        scenarios = tuple(scenarios)
        if scenarios and target != "C2":
            raise ValueError("box scenarios constrain C2 only (C1 is designed for Mnom)")
        if len({sc.name for sc in scenarios}) != len(scenarios):
            raise ValueError("scenario names must be unique")
        if not 0.0 < radius_limit <= 1.0:
            raise ValueError(f"radius_limit must lie in (0, 1], got {radius_limit!r}")
        self.bench = bench if bench is not None else load_benchmark()
        if abs(structure.h - self.bench.h) > 1e-12 * self.bench.h:
            raise ValueError(f"the structure samples at {structure.h:g} s, the benchmark "
                             f"at {self.bench.h:g} s")
        self.structure, self.target, self.margin = structure, target, float(margin)
        self.integrator = integrator
        self.scenarios, self.radius_limit = scenarios, float(radius_limit)
        self.scenario_margin = float(scenario_margin)
        self.key = (_key(self.bench), integrator, scenarios)
        names = [n for s in target_sets(target) for n in self.bench.model_names(s)]
        self.runs = [Run(n, None) for n in names] + [
            Run("nom", None, gain=g, delay=d) for g, d in stability_tests(self.bench).values()]
        # the linear screen also covers C2 on Mnom, which the Evaluator checks without a run
        self.screen = self.runs + ([Run("nom", None)] if target == "C2" else [])
        self.rule = {sc.name: sc.set for sc in scenarios}
        self.runs += [Run(sc.name, None) for sc in scenarios]

    # -- worker-side state -----------------------------------------------------
    def _state(self):
        with _LOCK:
            if self.key not in _CACHE:
                sim = Simulator(self.bench, workers=1, integrator=self.integrator)
                for sc in self.scenarios:
                    sim.register(sc.plant(self.bench))
                lin = {}
                for name in self.bench.model_names("all") + [sc.name for sc in self.scenarios]:
                    fam = sim.plant(name).linear_family()
                    lin[name] = [zoh(p.A, p.B[:, :1], self.bench.h) + (p.C,) for p in fam]
                _CACHE[self.key] = (sim, lin)
            return _CACHE[self.key]

    # -- the objective ------------------------------------------------------------
    def controller(self, x) -> DiscreteController:
        """The candidate controller at coordinates ``x``."""
        return self.structure.controller(np.asarray(x, dtype=float), f"{self.structure.name} "
                                         f"{self.target}")

    def radius(self, c: DiscreteController) -> float:
        """Largest closed-loop pole modulus over the screened linearized loops."""
        return max(self._radii(c, self.screen), default=0.0)

    def scenario_radii(self, c: DiscreteController) -> list[float]:
        """Largest closed-loop pole modulus of each scenario over its gear slopes."""
        return self._radii(c, [Run(sc.name, None) for sc in self.scenarios])

    def _radii(self, c: DiscreteController, runs) -> list[float]:
        _, lin = self._state()
        d0 = self.bench.control.delay_samples
        out = []
        for run in runs:
            delay = d0 if run.delay is None else run.delay
            out.append(max(spectral_radius(closed_loop_matrix(Ad, Bd, C, c, run.gain, delay))
                           for Ad, Bd, C in lin[run.model]))
        return out

    def __call__(self, x) -> Score:
        return self.batch([x])[0]

    def batch(self, xs) -> list[Score]:
        """Scores of several candidates, their runs simulated together.

        The runs of every candidate that passes the linear screen go to the
        simulator as one list (compiled calls of several runs each, metrics taken
        as the runs finish, no signals kept); ``obj(x)`` is ``obj.batch([x])[0]``,
        so a score does not depend on the batch it came in.
        """
        with one_blas_thread():
            scores: list[Score | None] = [None] * len(xs)
            todo = []
            for j, x in enumerate(xs):
                try:
                    c = self.controller(x)
                except (ControllerError, ValueError, FloatingPointError):
                    scores[j] = Score(math.inf, None, {}, math.inf, math.inf, "linear", 0)
                    continue
                rs = self.scenario_radii(c)
                r = max([self.radius(c)] + rs)
                if not r < 1.0:
                    scores[j] = Score(F_LINEAR * (1.0 + min(r - 1.0, 1e3)), None, {}, math.inf,
                                      r, "linear", 0)
                else:
                    todo.append((j, c, r, self._radius_violation(rs)))
            if todo:
                sim, _ = self._state()
                runs = [Run(run.model, c, run.gain, run.delay) for _, c, _, _ in todo
                        for run in self.runs]
                summaries = sim.map_runs(runs, self._summary)
                n = len(self.runs)
                for g, (j, _, r, rv) in enumerate(todo):
                    scores[j] = self._judge(summaries[g * n:(g + 1) * n], r, rv)
        return scores  # type: ignore[return-value]

    def _radius_violation(self, radii) -> float:
        """Relative violation of ``radius_limit`` summed over the scenarios."""
        if self.radius_limit >= 1.0:
            return 0.0
        return sum(max(0.0, r - self.radius_limit) / (1.0 - self.radius_limit) for r in radii)

    def _summary(self, res) -> tuple[float | None, bool, dict | None]:
        """What the score needs of one run: the share of the sequence it lasted if it
        diverged (else None), rings, its metrics (gain 1, benchmark delay)."""
        if res.diverged:
            return res.diverged_at / len(res.z), False, None
        m, run = self.bench.metrics, res.run
        # the linearized loops passed the screen; the nonlinear run may still ring
        rings = has_limit_cycle(res.z, m.limit_cycle_window, m.limit_cycle_ref_window,
                                m.limit_cycle_max, m.limit_cycle_decay)
        metrics = None
        if run.gain == 1.0 and run.delay is None:
            band = settle_band(self.bench, self.rule.get(run.model, run.model))
            metrics = compute_metrics(res.z, res.u, self._state()[0].sequence.holding,
                                      self.bench, band)
        return None, bool(rings), metrics

    def _judge(self, summaries, r: float, radius_violation: float = 0.0) -> Score:
        """The score of one candidate from its runs' summaries (in the order of ``runs``).

        Diverged runs score ``F_SIMULATION (1 + sum of the shares of the sequence
        they did not last)`` (``divergence="graded"``: CMA-ES still sees which
        candidates are closer to stable), or ``F_SIMULATION (1 + n - i)`` for the
        first diverged run ``i`` of ``n`` (``"order"``, the rule the shipped C1 was
        tuned with).
        """
        metrics, rings, lost = {}, 0, []
        for i, (lasted, ring, m) in enumerate(summaries):
            if lasted is not None:
                if self.divergence == "order":
                    return Score(F_SIMULATION * (1.0 + len(self.runs) - i), None, {}, math.inf,
                                 r, "unstable", len(summaries))
                lost.append(1.0 - lasted)
                continue
            rings += ring
            if m is not None:
                metrics[self.runs[i].model] = m
        if lost:
            return Score(F_SIMULATION * (1.0 + sum(lost)), None, {}, math.inf, r, "unstable",
                         len(summaries))
        return self._score(metrics, r, rings + radius_violation)

    def _score(self, metrics: dict[str, dict], r: float, rings: float) -> Score:
        b = self.bench
        listed = {k: m for k, m in metrics.items() if k not in self.rule}
        viol = violation(b, listed, self.margin, start=float(rings))
        for name, m in metrics.items():
            if name in self.rule:       # a scenario: judged by its set's rule, no cost
                viol = violation(b, {self.rule[name]: m}, self.scenario_margin, start=viol)
        if self.target == "C1":
            sets = {"nom": set_cost(metrics["nom"], b)}
        else:
            sets = {s: set_cost(worst_metrics([metrics[n] for n in b.model_names(s)]), b)
                    for s in target_sets(self.target)}
        cost = target_cost(b, self.target, sets)
        return Score(cost + W_VIOLATION * viol, cost, sets, viol, r, "simulated",
                     len(self.runs))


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
                                                                            1e-300)
        claimed = bool(self.info.get("met", self.met))
        checks = [Check("Evaluator cost vs claimed (relative difference)", rel, 1e-6,
                        rel <= 1e-6),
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
        from ..plotting.tune import plot_convergence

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
    import cma

    bench = bench if bench is not None else load_benchmark()
    if callback == "auto":
        callback = Progress()
    if isinstance(callback, Progress):
        callback.budget = budget
    objective = TuningObjective(structure, target, bench, margin, integrator, scenarios,
                                radius_limit, scenario_margin, divergence)
    lo, hi = structure.bounds
    opts = {"seed": seed, "bounds": [lo.tolist(), hi.tolist()], "verbose": -9,
            "maxfevals": budget, "tolx": tolx}
    if popsize:
        opts["popsize"] = popsize
    es = cma.CMAEvolutionStrategy(structure.x0.tolist(), sigma0, opts)
    pool = get_backend(backend, workers, address)
    kind, n_workers = pool.kind, pool.workers
    search = _Search(objective, pool, verify)
    try:
        search.score([structure.x0])          # the start first: a feasible start is kept
        while not es.stop() and search.evaluations < budget:
            X = es.ask()[:budget - search.evaluations]
            scores = search.score(X)
            if len(X) == es.popsize:          # a generation cut by the budget is not told
                es.tell(X, [s.f for s in scores])
            search.record(scores, float(es.sigma), callback)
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


# -- robust tuning: the box as scenarios ----------------------------------------------------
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
                          for c in self.checks)
        return (f"{self.index:5d}{'p' if self.polish else ' '}{self.scenarios:9d}   {cost}  "
                f"{'met' if self.met else 'NOT met':7s}  {boxes}  "
                f"{'holds' if self.holds else f'+{len(self.added)} scenarios'}")


@dataclass(frozen=True, eq=False, kw_only=True)
class RobustTuneResult(TuneResult):
    """Outcome of :func:`tune_robust`: a holding round's :class:`TuneResult`, with the rounds.

    ``rounds`` records every round (scenarios, cost, box checks), ``chosen`` the
    index of the round returned (the last one that held), ``scenarios`` the
    scenarios it was tuned with, ``settings`` the box check's budget and margins.
    """

    rounds: tuple = ()
    scenarios: tuple = ()
    settings: Any = None
    chosen: int = -1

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
        from ..evaluation.checks import linearized_radii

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
    parts = tuple(type(p)(*v) for p, v in zip(structure.parts, structure.values(x)))
    return Structure(parts, structure.h, structure.name)


def _scenarios_of(offenders, start: int) -> tuple:
    return tuple(Scenario.from_factors(f"{o.box} box {start + i + 1}", o.box, o.factors)
                 for i, o in enumerate(offenders))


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
    settings : BoxSettings, optional
        Budget and margins of the box check (default: 1024 samples, 16 runs,
        seed 0, no certificate, radius limit 0.9998, ratio limit 0.95).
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
    ...             settings=BoxSettings(samples=4, runs=1, certify=False, margins=False))
    Traceback (most recent call last):
    ...
    robustdesign.design.result.DesignError: robust tuning: after 1 round(s) the box search still finds 8 point(s) breaking the margins, e.g. M1: settling: Ts1 = 3.921 s >= 3 s (band 0.1 mm)
    """
    from ..analysis.uncertainty import UncertaintyBox
    from ..evaluation.boxcheck import BoxSettings, check_box
    from .result import DesignError

    bench = bench if bench is not None else load_benchmark()
    settings = settings if settings is not None else BoxSettings(
        samples=1024, runs=16, certify=False, margins=False, radius_limit=0.9998,
        ratio_limit=0.95)
    boxes = tuple(boxes) if boxes is not None else tuple(bench.uncertainty)
    box_of = {b.name: b for b in (UncertaintyBox.from_benchmark(bench, b)
                                  if isinstance(b, str) else b for b in boxes)}
    names = tuple(box_of)
    scen, history, start = tuple(scenarios), [], structure
    say = progress or (lambda text: None)
    if prime:
        c0 = structure.controller(structure.x0)
        found = [o for n in names for o in
                 check_box(c0, box_of[n], n, settings, offenders=add).offending(add)]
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
        checks = tuple(check_box(res.controller, box_of[n], n, settings, offenders=add)
                       for n in names)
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
                                chosen=k)
    last = history[-1]
    example = next(o for c in last.checks for o in c.offending(add))
    err = DesignError(f"robust tuning: after {rounds} round(s) the box search still finds "
                      f"{len(last.added)} point(s) breaking the margins, e.g. "
                      f"{example.box}: {example.why}")
    err.rounds = tuple(history)
    raise err


# -- the registered method --------------------------------------------------------------
@dataclass(frozen=True)
class TunedDesign:
    """Spec of the registered method ``tuned``: CMA-ES stages from the reference PID.

    C1: (1) the four PID gains from the reference PID on V_nom (``pid_budget``
    evaluations, step ``pid_sigma``), (2) that PID followed by biquads that start
    as the identity at ``start_freqs`` (Hz; near the arm's first two resonances
    of the soft and the stiff gear segment) with damping ``start_zeta``, on
    V_nom.  C2: (3) the same structure started at the C1 partner's values, on
    beta_1 V_1 + beta_2 V_2.  ``budget`` and ``sigma`` are those of the last
    stage; ``seed`` makes a run reproducible on any number of workers.
    ``divergence`` is the objective's penalty of diverged runs (the shipped C1
    was tuned with ``"order"``).  ``integrator`` is the candidates' plant
    integrator: the shipped C1 was
    tuned on the RK4 reference, so that is the default that reproduces it
    (the exact maps are about 3x faster, but CMA-ES then takes another path).

    ``box`` makes stage 3 robust (:func:`tune_robust`): up to ``rounds``
    tunings, each adding the box points its check finds breaking the margins
    of ``box`` (a :class:`~robustdesign.evaluation.boxcheck.BoxSettings`) as
    scenarios, ``add`` per box and round (the first round starts with what the
    check finds at C1, the later ones with ``round_budget`` evaluations each,
    then ``polish = (budget, sigma)`` from the first that holds);
    None tunes on the listed models only.  ``extra_freqs`` (Hz) appends
    biquads to C2 that start as the identity, more freedom for the box.
    """

    target: str
    budget: int
    sigma: float
    pid_budget: int = 400
    pid_sigma: float = 0.2
    start_freqs: tuple[float, ...] = (9.0, 15.0)
    start_zeta: float = 0.3
    seed: int = 2005
    backend: str = "local"
    workers: int = 2
    popsize: int | None = None
    report_every: int = 10
    integrator: str = "rk4"
    box: Any = None
    rounds: int = 5
    add: int = 4
    round_budget: int | None = None
    polish: tuple | None = None
    divergence: str = "graded"
    extra_freqs: tuple[float, ...] = ()


def _every(n: int, progress):
    if progress is None:
        return None

    def callback(g):
        if g.generation % n == 0:
            progress(f"gen {g.generation:4d}  evals {g.evaluations:6d}  best f "
                     f"{g.best_f:10.2f}  best V "
                     + (f"{g.best_cost:8.3f}" if g.best_cost is not None else "       -")
                     + f"  sigma {g.sigma:.3g}")
    return callback


def design_tuned(family, spec: TunedDesign, *, partner=None, bench=None,
                 progress=None) -> TuneResult:
    """Direct tuning of ``spec.target`` (stages in :class:`TunedDesign`).

    The registered entry point (:mod:`robustdesign.design.method`); C2 needs
    the tuned C1 as ``partner``.  ``family`` names the members the loops are
    promised stable on (the objective screens every gear slope itself).
    """
    bench = bench if bench is not None else load_benchmark()
    say = progress or (lambda text: None)
    with get_backend(spec.backend, spec.workers) as pool:
        common = dict(bench=bench, backend=pool, seed=spec.seed, popsize=spec.popsize,
                      integrator=spec.integrator, divergence=spec.divergence)
        if spec.target == "C1":
            ref = bench.reference_controller
            say(f"stage 1: PID gains from the reference PID, {spec.pid_budget} evaluations")
            pid = tune(pid_structure(ref.Kp, ref.Ki, ref.Kd, ref.Tf, h=bench.h), "C1",
                       budget=spec.pid_budget, sigma0=spec.pid_sigma,
                       callback=_every(spec.report_every, progress), **common)
            say(str(pid))
            say(f"stage 2: C1 = PID + {len(spec.start_freqs)} biquads, {spec.budget} "
                f"evaluations")
            start = Structure((PID(*pid.structure.values(pid.x)[0]),)
                              + tuple(Biquad(f, spec.start_zeta, f, spec.start_zeta)
                                      for f in spec.start_freqs), bench.h, "PID + biquads")
            res = tune(start, "C1", budget=spec.budget, sigma0=spec.sigma,
                       callback=_every(2 * spec.report_every, progress), **common)
        else:
            if not isinstance(partner, TuneResult):
                raise ValueError("tuned C2 starts from the tuned C1: pass it as partner")
            say(f"stage 3: C2 from C1 on M1 and M2, {spec.budget} evaluations")
            values = partner.structure.values(partner.x)
            start = Structure((PID(*values[0]),) + tuple(Biquad(*v) for v in values[1:])
                              + tuple(Biquad(f, spec.start_zeta, f, spec.start_zeta)
                                      for f in spec.extra_freqs), bench.h, "PID + biquads")
            options = dict(budget=spec.budget, sigma0=spec.sigma, partner=partner.controller,
                           callback=_every(spec.report_every // 2 or 1, progress), **common)
            if spec.box is None:
                res = tune(start, "C2", **options)
            else:
                say(f"robust over the boxes: up to {spec.rounds} rounds, +{spec.add} "
                    "scenarios per box and round")
                seed = options.pop("seed")
                res = tune_robust(start, options.pop("bench"), rounds=spec.rounds,
                                  settings=spec.box, add=spec.add, seed=seed, prime=True,
                                  round_budget=spec.round_budget, polish=spec.polish,
                                  progress=say, **options)
    say(str(res))
    members = tuple(m.name for m in target_members(family, spec.target))
    return replace(res, method="tuned",
                   controller=res.controller.with_name(f"tuned {spec.target}"),
                   designed_for=members)


def _defaults() -> dict:
    from ..evaluation.boxcheck import BoxSettings

    # C2 must hold on the M1 and M2 boxes (the box requirement), with margins: no closed-loop
    # pole modulus above 0.9998 (a decay of 0.4 1/s at h = 0.5 ms), no settling time
    # or TNOISE above 95 % of its limit, as far as 1024 Sobol' points + the corners
    # (linear) and 16 + the linear worst points (nonlinear) can tell
    box = BoxSettings(samples=1024, runs=16, certify=False, margins=False,
                      radius_limit=0.9998, ratio_limit=0.95)
    return {"C1": TunedDesign("C1", budget=3000, sigma=0.15, divergence="order"),
            "C2": TunedDesign("C2", budget=2000, sigma=0.2, integrator="exact", box=box,
                              rounds=6, round_budget=800, polish=(2500, 0.07))}


METHOD = Method("tuned", "direct tuning of a PID + biquads on the benchmark cost (CMA-ES)",
                TunedDesign, design_tuned, _defaults,
                lambda: TunedDesign("C1", budget=12, sigma=0.15, pid_budget=12, popsize=6,
                                    backend="serial", workers=1),
                Reproducibility(freqresp_rtol=None, cost_rtol=1e-2, chaotic=(
                    "CMA-ES ranks candidates by V; a last digit that reorders two of them "
                    "sends the search on another path")))
