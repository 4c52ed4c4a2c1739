"""The tuning objective: a structure's candidates scored on the benchmark's runs.

Part of :mod:`robustdesign.design.tune` (the problem and the penalty: its docstring).
"""
from __future__ import annotations

import hashlib
import math
import pickle
import threading
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..._tolerances import DT_RTOL
from ...sampled import closed_loop_matrix, spectral_radius, zoh
from ...benchmark import Benchmark, load_benchmark
from ...controller import ControllerError, DiscreteController
from ...evaluation.metrics import compute_metrics, has_limit_cycle, set_cost, worst_metrics
from ...evaluation.requirements import (settle_band, stability_tests, target_cost, target_sets,
                                        violation)
from ...simulate import Run, Simulator
from ...threads import one_blas_thread
from ..structures import Structure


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
    band and time and keep TNOISE below the limit.  A ``linear`` scenario (a
    point of a box grown for a stability margin, outside the box itself) is
    screened on its linearized loops only: no run, no settling rule.

    Attributes
    ----------
    name : str
        The model's name in the simulator (unique among the scenarios).
    set : {"M1", "M2"}
        Whose band and settling rule apply.
    factors : tuple of (str, float)
        All twelve factors on the nominal (``model_sets.csv`` names).
    linear : bool
        Only the spectral radius of its linearized loops is constrained.

    Examples
    --------
    >>> s = Scenario.from_factors("M2 box 1", "M2", {"k1": 1.3, "d1": 0.5})
    >>> s.plant().gear.k1_high / Scenario.from_factors("n", "M1", {}).plant().gear.k1_high
    1.3
    """

    name: str
    set: str
    factors: tuple
    linear: bool = False

    @classmethod
    def from_factors(cls, name: str, set: str, factors: dict,
                     linear: bool = False) -> "Scenario":
        """A scenario from the factors that differ from 1 (the others are 1)."""
        from ...benchmark.definition import FACTOR_FIELDS

        unknown = sorted(k for k in factors if k not in FACTOR_FIELDS)
        if unknown:
            raise ValueError(f"unknown factor(s) {', '.join(unknown)}; factors are "
                             f"{', '.join(FACTOR_FIELDS)}")
        if set not in ("M1", "M2"):
            raise ValueError(f"a scenario is judged by the rule of 'M1' or 'M2', got {set!r}")
        full = {k: float(factors.get(k, 1.0)) for k in FACTOR_FIELDS}
        return cls(name, set, tuple(full.items()), bool(linear))

    def plant(self, bench: Benchmark | None = None):
        """The nonlinear model (:meth:`robustdesign.plant.Plant.from_factors`)."""
        from ...plant import Plant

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
        ``(r - radius_limit) / (1 - radius_limit)``; 1.0: none.  A ``linear``
        scenario is held to a radius below 1 alone.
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
        if abs(structure.h - self.bench.h) > DT_RTOL * self.bench.h:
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
        self.rule = {sc.name: sc.set for sc in scenarios if not sc.linear}
        self.runs += [Run(sc.name, None) for sc in scenarios if not sc.linear]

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
        """Relative violation of ``radius_limit`` summed over the scenarios (``radii`` in
        their order); the ``linear`` (margin) ones are held to stability alone."""
        if self.radius_limit >= 1.0:
            return 0.0
        return sum(max(0.0, r - self.radius_limit) / (1.0 - self.radius_limit)
                   for r, sc in zip(radii, self.scenarios) if not sc.linear)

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
