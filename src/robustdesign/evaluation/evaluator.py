"""The judge: run a controller pair through the benchmark and score it.

C1 runs on Mnom (V_nom); C2 on the ten models of M1 (V1) and of M2 (V2);
both on Mnom with the loop gain x2.5 and with the 2 ms delay.  The cost is
eq. (17)-(20) of the paper with the definition's weights; the requirements
are those of its section 7 (BENCHMARK.md, "Requirements").
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..benchmark import Benchmark, DefinitionError, load_benchmark
from ..controller import ControllerError, DiscreteController, printable
from ..simulate import Run, RunResult, Simulator
from ..threads import one_blas_thread
from .checks import Stability, linearized_radii, stability_of
from .metrics import (UNITS, compute_metrics, cost_formula, set_cost, total_cost,  # noqa: F401
                      unit, worst_metrics)
from .metrics import unit
from .requirements import (settle_band, settle_limit, settle_names, settle_text,
                           settle_windows, stability_tests)

__all__ = ["MAX_ORDER", "check_order", "open_loop", "Failure", "ModelEvaluation", "SetEvaluation", "Evaluation", "Evaluator",
           "evaluate"]

#: Highest controller order the evaluator takes: a run costs order^2 per sample
#: (an order-100 pair takes about half a minute on two cores; order 2,500 would
#: take hours).  Reduce larger controllers first
#: (:func:`robustdesign.analysis.balanced_truncation`).
MAX_ORDER = 100


class Failure(str):
    """The text of one unmet requirement, with what it is about.

    A ``str`` (so it prints and serializes as its text) that also carries
    ``requirement`` (``"settling"``, ``"tnoise"``, ``"stable"``, ``"gain_C1"``,
    ``"delay_C1"``, ``"gain_C2"``, ``"delay_C2"``) and ``model`` (``"Mnom"``,
    ``"M1:3"``, ...).

    Examples
    --------
    >>> f = Failure("torque noise too high on M2:1", "tnoise", "M2:1")
    >>> f.requirement, f.model, f.startswith("torque")
    ('tnoise', 'M2:1', True)
    """

    requirement: str
    model: str

    def __new__(cls, text: str, requirement: str, model: str):
        obj = super().__new__(cls, text)
        obj.requirement, obj.model = requirement, model
        return obj


@dataclass(frozen=True, eq=False)
class ModelEvaluation:
    """One run: its metrics (None if it diverged) and its stability verdict."""

    name: str
    controller: str
    metrics: dict[str, float] | None
    stability: Stability
    result: RunResult | None = field(default=None, repr=False)

    @property
    def stable(self) -> bool:
        """The run's stability verdict."""
        return self.stability.stable


@dataclass(frozen=True)
class SetEvaluation:
    """A model set's cost ``V_set`` and its metric-wise worst case.

    ``V`` and ``metrics`` are None when a run of the set diverged (an
    unstable model has no metrics, so the set has no cost).
    """

    name: str
    V: float | None
    metrics: dict[str, float] | None
    worst_model: dict[str, str] | None


@dataclass(frozen=True, eq=False)
class Evaluation:
    """The full verdict on a controller pair.

    Attributes
    ----------
    sets : dict
        ``"nom"``, ``"M1"``, ``"M2"`` -> :class:`SetEvaluation` (only nom when quick).
    models : dict
        ``"nom"``, ``"M1:1"``, ... -> :class:`ModelEvaluation`.
    checks : dict
        ``"gain_C1"``, ``"delay_C1"``, ``"gain_C2"``, ``"delay_C2"`` -> runs on Mnom.
    failures : list of Failure
        Every requirement that is not met, the model named (each a ``str``).
    V : float or None
        The total cost ``0.6 V_nom + V1 + 0.3 V2``; **None** when a run of
        Mnom, M1 or M2 diverged (an unstable model has no cost) and in a
        quick evaluation.  The table prints "unstable" (or "-") for it;
        evaluations sort by :attr:`score` (``V``, or ``inf`` without one), so
        ``min(evaluations)`` is the best and never raises.
    formula : str
        The text of the cost formula, from the definition's weights.
    windows : dict
        Settling metric -> its event window's length (s): the value of a run
        that never settled, shown as "never" in the table.
    controllers : dict
        ``"C1"``, ``"C2"`` -> ``{"order", "unstable_poles", "max_modulus"}`` of
        each linear controller (:func:`open_loop`): an open-loop unstable
        controller is legitimate when the loop is stable, and worth knowing.

    Examples
    --------
    >>> from robustdesign import DiscreteController, reference_pid
    >>> pid = reference_pid()
    >>> flipped = DiscreteController(pid.A, pid.B, -pid.C, -pid.D, pid.dt, "flipped")
    >>> good, bad = evaluate(pid), evaluate(flipped)
    >>> bad.V is None, bad.score, good < bad, min(bad, good) is good
    (True, inf, True, True)
    """

    definition: str
    c1: str
    c2: str
    quick: bool
    sets: dict[str, SetEvaluation]
    models: dict[str, ModelEvaluation]
    checks: dict[str, ModelEvaluation]
    failures: list[Failure]
    V: float | None
    formula: str = ""
    windows: dict = field(default_factory=dict)
    controllers: dict = field(default_factory=dict)

    @property
    def score(self) -> float:
        """``V``, or ``inf`` when it is None (an unstable model, or quick: then ``V_nom``)."""
        if self.quick:
            return math.inf if self.nom.V is None else self.nom.V
        return math.inf if self.V is None else self.V

    def __lt__(self, other: "Evaluation") -> bool:
        """Order by :attr:`score`: lower cost first, evaluations without a cost last."""
        if not isinstance(other, Evaluation):
            return NotImplemented
        return self.score < other.score

    @property
    def met(self) -> bool:
        """True when every requirement holds."""
        return not self.failures

    @property
    def nom(self) -> SetEvaluation:
        """The Mnom result (C1)."""
        return self.sets["nom"]

    def to_dict(self) -> dict:
        """The ``robustdesign evaluate --json`` document."""
        def set_doc(s: SetEvaluation) -> dict:
            return {"V": s.V, "metrics": s.metrics}

        doc = {"definition": self.definition, "V": self.V}
        for name in ("nom", "M1", "M2"):
            if name in self.sets:
                doc[name] = set_doc(self.sets[name])
        doc["models"] = {k: {"metrics": m.metrics, "stable": m.stable}
                         for k, m in self.models.items()}
        doc["checks"] = {k: {"stable": c.stable} for k, c in self.checks.items()}
        doc["requirements"] = {"met": self.met, "failures": [str(f) for f in self.failures]}
        doc["units"] = {"V": "1 (the cost; the reference PID's V_nom is 100)",
                        "metrics": {k: unit(k) for k in _metric_names(self)},
                        "never settled": "a settling time equal to its event window's length"}
        doc["controllers"] = self.controllers
        return doc

    def to_json(self, indent: int | None = 1) -> str:
        """:meth:`to_dict` as JSON text (NaN-free: a diverged run's metrics are null)."""
        return json.dumps(self.to_dict(), indent=indent, allow_nan=False)

    def table(self) -> str:
        """A readable table: metrics per set, costs, checks and requirements."""
        from .tables import evaluation_table

        return evaluation_table(self)

    def __str__(self) -> str:
        return self.table()

    def plot(self, **kwargs):
        """Tool position and torque of the runs (see ``robustdesign.plotting``)."""
        from ..plotting import plot_evaluation

        return plot_evaluation(self, **kwargs)


class Evaluator:
    """Evaluate controller pairs on one benchmark definition.

    Parameters
    ----------
    bench : Benchmark, optional
        The definition (default: the shipped one).
    simulator : Simulator, optional
        Default: a :class:`~robustdesign.simulate.Simulator` of ``bench``.
    keep_signals : bool
        Keep each run's z and u in the result (for plots); False saves memory.

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> ev = Evaluator().evaluate(reference_pid(), quick=True)
    >>> round(ev.nom.V, 1)
    100.0
    """

    def __init__(self, bench: Benchmark | None = None, simulator: Simulator | None = None,
                 keep_signals: bool = True):
        self.bench = bench if bench is not None else (
            simulator.bench if simulator is not None else load_benchmark())
        self.simulator = simulator if simulator is not None else Simulator(self.bench)
        self.keep_signals = keep_signals
        extra = [s for s in self.bench.model_sets if s not in ("M1", "M2")]
        if extra:  # the cost (eq. 17-20) and the band rules name M1 and M2 only
            raise DefinitionError(
                f"model set {extra[0]!r} of the definition is not part of the benchmark's "
                "cost and requirements (M1 and M2 only), so it cannot be evaluated; judge "
                "its models one by one with 'robustdesign evaluate C --model FACTORS --set "
                "M1|M2' (robustdesign.evaluation.evaluate_model)")

    def runs(self, c1, c2, quick: bool) -> dict[str, Run]:
        """The runs of an evaluation by name (models first, then the checks)."""
        runs = {"nom": Run("nom", c1)}
        if not quick:
            for name in self.bench.model_names("M1") + self.bench.model_names("M2"):
                runs[name] = Run(name, c2)
        pairs = [("C1", c1)] + ([] if quick else [("C2", c2)])
        for label, c in pairs:
            for test, (gain, delay) in stability_tests(self.bench).items():
                runs[f"{test}_{label}"] = Run("nom", c, gain=gain, delay=delay)
        return runs

    def evaluate(self, c1, c2=None, quick: bool = False,
                 progress: Callable[[int, int], None] | None = None) -> Evaluation:
        """Run every simulation of the benchmark and score the pair.

        Parameters
        ----------
        c1 : DiscreteController or controller object
            The controller for Mnom.
        c2 : optional
            The robust controller for M1 and M2 (default: ``c1``).
        quick : bool
            Mnom only (V_nom and the C1 checks).
        progress : callable, optional
            ``progress(done, total)`` after each run.
        """
        c2 = c1 if c2 is None else c2
        for c in (c1, c2):
            check_order(c)
        with one_blas_thread():        # small matrices only (checks, segment maps)
            return self._evaluate(c1, c2, quick, progress)

    def _evaluate(self, c1, c2, quick, progress) -> Evaluation:
        runs = self.runs(c1, c2, quick)
        if self.keep_signals:
            results = self.simulator.run_many(runs.values(), progress)
            judged = {k: self._judge(k, r) for k, r in zip(runs, results)}
        else:   # judged as each run finishes, its signals dropped
            key = {id(r): k for k, r in runs.items()}
            judged = dict(zip(runs, self.simulator.map_runs(
                runs.values(), lambda r: self._judge(key[id(r.run)], r), progress)))
        models = {k: v for k, v in judged.items() if ":" in k or k == "nom"}
        checks = {k: v for k, v in judged.items() if k not in models}
        sets = {"nom": self._set("nom", [models["nom"]])}
        if not quick:
            for s in ("M1", "M2"):
                sets[s] = self._set(s, [models[n] for n in self.bench.model_names(s)])
        V = None if quick else total_cost(sets["nom"].V, sets["M1"].V, sets["M2"].V,
                                          self.bench)
        failures = self._failures(sets, models, checks, c1, c2, quick)
        pair = [("C1", c1)] + ([] if quick else [("C2", c2)])
        controllers = {k: open_loop(c) for k, c in pair if isinstance(c, DiscreteController)}
        return Evaluation(self.bench.definition, _label(c1), _label(c2), quick, sets,
                          models, checks, failures, V, cost_formula(self.bench),
                          settle_windows(self.bench), controllers)

    # -- internals -----------------------------------------------------------
    def _band(self, model: str) -> float:
        return settle_band(self.bench, model)

    def _judge(self, key: str, result: RunResult) -> ModelEvaluation:
        run = result.run
        plant = self.simulator.plant(run.model)
        metrics = None
        if not result.diverged:
            metrics = compute_metrics(result.z, result.u, self.simulator.sequence.holding,
                                      self.bench, self._band(run.model))
        label = "C1" if key == "nom" or key.endswith("C1") else "C2"
        return ModelEvaluation(key, label, metrics, stability_of(result, plant, self.bench),
                               result if self.keep_signals else None)

    def _set(self, name: str, members: list[ModelEvaluation]) -> SetEvaluation:
        worst = worst_metrics([m.metrics for m in members])
        who = None
        if worst is not None:
            who = {k: max(members, key=lambda m: m.metrics[k]).name for k in worst}
        return SetEvaluation(name, set_cost(worst, self.bench), worst, who)

    def _failures(self, sets, models, checks, c1, c2, quick) -> list[Failure]:
        req, out = self.bench.requirements, []
        for name, m in models.items():
            who = _pretty(name)
            if not m.stable:
                out.append(Failure(f"unstable: model {who} ({m.controller}), "
                                   f"{m.stability.reason()}", "stable", who))
                continue
            limit = settle_limit(self.bench, name)
            band = self._band(name) * 1e3
            windows = settle_windows(self.bench)
            for ts in settle_names(self.bench):
                if m.metrics[ts] >= limit:
                    text = settle_text(ts, m.metrics[ts], windows.get(ts), limit)
                    out.append(Failure(f"settling: {text} on model {who} (band {band:g} mm)",
                                       "settling", who))
            if m.metrics["TNOISE"] >= req.tnoise_max:
                out.append(Failure(f"torque noise: TNOISE = {m.metrics['TNOISE']:.3f} Nm >= "
                                   f"{req.tnoise_max:g} Nm on model {who}", "tnoise", who))
        for name, c in checks.items():
            if not c.stable:
                test, label = name.split("_")
                what = (f"loop gain x{req.gain_factor:g}" if test == "gain"
                        else f"delay {req.delay_test_samples} samples")
                out.append(Failure(f"unstable: {label} on model Mnom with {what}, "
                                   f"{c.stability.reason()}", name, "Mnom"))
        if not quick and isinstance(c2, DiscreteController) and not _same(c1, c2):
            plant = self.simulator.plant("nom")
            k1, r = max(linearized_radii(plant, c2, self.bench.h,
                                         delay=self.bench.control.delay_samples),
                        key=lambda kr: kr[1])
            if r >= 1.0:
                out.append(Failure(f"unstable: C2 on model Mnom, linearized loop unstable at "
                                   f"k1 = {k1:.4g} Nm/rad (pole modulus {r:.7g})", "stable",
                                   "Mnom"))
        return out


def _metric_names(ev) -> list[str]:
    first = next((m.metrics for m in ev.models.values() if m.metrics), None)
    return list(first) if first else []


def _pretty(name: str) -> str:
    return "Mnom" if name == "nom" else name


def open_loop(c: DiscreteController) -> dict:
    """Order, number of poles outside the unit circle and the largest pole modulus.

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> open_loop(reference_pid())          # poles at 1 (the integrator) and 1/3
    {'order': 2, 'unstable_poles': 0, 'max_modulus': 1.0}
    """
    p = c.poles()
    return {"order": c.order, "unstable_poles": int(c.unstable_poles().size),
            "max_modulus": round(float(np.abs(p).max()), 6) if p.size else 0.0}


def _label(c) -> str:
    return printable(getattr(c, "name", type(c).__name__))


def check_order(c) -> None:
    """Raise :class:`ControllerError` for a linear controller above :data:`MAX_ORDER`.

    Examples
    --------
    >>> import numpy as np
    >>> big = DiscreteController(np.eye(101) / 2, np.ones((101, 1)), np.ones((1, 101)),
    ...                          [[0.0]], 0.0005, "big")
    >>> check_order(big)
    Traceback (most recent call last):
    ...
    robustdesign.controller.ControllerError: controller 'big' has order 101; the evaluator takes orders up to 100 (a run costs order^2 per sample); reduce it first, e.g. robustdesign.balanced_truncation
    """
    if isinstance(c, DiscreteController) and c.order > MAX_ORDER:
        raise ControllerError(
            f"controller {printable(c.name)!r} has order {c.order}; the evaluator takes "
            f"orders up to {MAX_ORDER} (a run costs order^2 per sample); reduce it "
            "first, e.g. robustdesign.balanced_truncation")


def _same(c1, c2) -> bool:
    """The same controller (one object, or equal matrices and sample time)."""
    if c1 is c2:
        return True
    if not (isinstance(c1, DiscreteController) and isinstance(c2, DiscreteController)):
        return False
    return c1.dt == c2.dt and all(np.array_equal(getattr(c1, k), getattr(c2, k))
                                  for k in "ABCD")


def evaluate(c1, c2=None, quick: bool = False, bench: Benchmark | None = None,
             progress: Callable[[int, int], None] | None = None) -> Evaluation:
    """Evaluate a controller pair on the benchmark (see :class:`Evaluator`).

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> ev = evaluate(reference_pid(), quick=True)
    >>> ev.met, ev.failures[0]
    (False, 'settling: Ts1 never settled within its 5 s window (limit 3 s) on model Mnom (band 0.1 mm)')
    """
    return Evaluator(bench).evaluate(c1, c2, quick=quick, progress=progress)
