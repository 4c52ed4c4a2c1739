"""Nonlinear performance on any model: one model of your own, or the worst over a box.

A C2 is robust over a box (BENCHMARK.md, "Uncertainty boxes") when every
model in it, at every gear slope, meets that set's requirements: stable
(finite run, no limit cycle, linearized loop stable), settling within the
set's band and time, torque noise below the limit.  This module judges one
model by those rules (:func:`evaluate_model`) and searches a box for the
worst one (:func:`worst_case_performance`): the full nonlinear simulation of
the benchmark's sequence at seeded space-filling points (plus any points the
caller adds, e.g. the linear analysis' worst), then a derivative-free
pattern search (compass search, Kolda, Lewis & Torczon, SIAM Review 45, 2003)
from the worst few, on a :mod:`robustdesign.parallel` backend.

Band and time rule of a model: the rule of the set named (``"nom"`` and
``"M1"``: 0.1 mm and 3 s; ``"M2"``: 0.3 mm and 4 s).  Without a set, a model
inside the M1 box is judged by M1's rule, one inside the M2 box by M2's, and
any other model needs the set named explicitly.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np

from .._tolerances import FACTOR_TOL
from ..analysis.uncertainty import UncertaintyBox, UncertaintyError, off_nominal
from ..benchmark import Benchmark, load_benchmark
from ..benchmark.definition import FACTOR_FIELDS
from ..plant import Plant
from ..simulate import Run, Simulator
from .checks import Stability, stability_of
from .metrics import compute_metrics, peak_to_peak
from .requirements import never_settled, settle_text

__all__ = ["set_rule", "ModelVerdict", "evaluate_model", "WorstPerformance",
           "worst_case_performance", "parse_factors"]


def set_rule(bench: Benchmark, set: str) -> tuple[float, float]:
    """``(band in m, settling limit in s)`` of a set's requirements.

    Examples
    --------
    >>> set_rule(load_benchmark(), "M2")
    (0.0003, 4.0)
    """
    req = bench.requirements
    if set in ("nom", "M1"):
        return req.band_nom_M1, req.settle_max_nom_M1
    if set == "M2":
        return req.band_M2, req.settle_max_M2
    raise UncertaintyError(f"no band/settling rule for set {set!r}: the definition gives "
                           "them for 'nom', 'M1' and 'M2' only")


def parse_factors(text: str) -> dict[str, float]:
    """``"Jm=1.05,k1=0.9"`` -> ``{"Jm": 1.05, "k1": 0.9}`` (the CLI's ``--model``).

    Examples
    --------
    >>> parse_factors("Jm=1.05, k1=0.9")
    {'Jm': 1.05, 'k1': 0.9}
    """
    out = {}
    for item in filter(None, (s.strip() for s in text.split(","))):
        name, eq, value = item.partition("=")
        name = name.strip()
        if not eq:
            raise UncertaintyError(f"model factor {item!r} must read name=value")
        if name not in FACTOR_FIELDS:
            raise UncertaintyError(f"unknown factor {name!r}; factors are "
                                   f"{', '.join(FACTOR_FIELDS)}")
        try:
            v = float(value)
        except ValueError:
            raise UncertaintyError(f"factor {name} must be a number, got {value.strip()!r}") from None
        if not (math.isfinite(v) and v > 0):
            raise UncertaintyError(f"factor {name} = {value.strip()} must be positive and "
                                   "finite (a physical parameter times it must stay positive)")
        if name in out:
            raise UncertaintyError(f"factor {name} is given twice")
        out[name] = v
    if not out:
        raise UncertaintyError("no factors given (want e.g. Jm=1.05,k1=0.9)")
    return out


def _default_set(bench: Benchmark, factors: Mapping[str, float]) -> str:
    for s in ("M1", "M2"):
        spec = bench.uncertainty.get(s)
        if spec and all(spec.bounds(f)[0] - FACTOR_TOL <= v <= spec.bounds(f)[1] + FACTOR_TOL
                        for f, v in factors.items()):
            return s
    raise UncertaintyError("the model lies outside the M1 and M2 boxes: name the set whose "
                           "band and settling rule should judge it (set='M1' or 'M2')")


@dataclass(frozen=True, eq=False)
class ModelVerdict:
    """One model judged by a set's requirements.

    Attributes
    ----------
    name : str
    factors : dict
        All twelve factors.
    set : str
        The rule used (band and settling limit).
    metrics : dict or None
        The fifteen metrics (None if the run diverged).
    stability : Stability
    limit_cycle_pp : float
        z's peak-to-peak (m) over the late window (whether decaying or not).
    failures : list of str
    point : ndarray or None
        Normalized coordinates when the model is a point of a box.
    """

    name: str
    factors: dict
    set: str
    metrics: dict | None
    stability: Stability
    limit_cycle_pp: float
    failures: list
    point: np.ndarray | None = field(default=None, repr=False)

    @property
    def met(self) -> bool:
        """True when the model meets every requirement of its set."""
        return not self.failures

    def ratio(self, bench: Benchmark) -> float:
        """Worst requirement ratio: settling / limit, TNOISE / limit (inf if unstable).

        A sustained limit cycle makes the model unstable (inf); the ratio is
        what the compass search maximizes.
        """
        if not self.stability.stable or self.metrics is None:
            return math.inf
        _, limit = set_rule(bench, self.set)
        ts = max(self.metrics[e.settle] for e in bench.sequence.events if e.settle) / limit
        return max(ts, self.metrics["TNOISE"] / bench.requirements.tnoise_max)

    def table(self) -> str:
        """Metrics and verdict as text."""
        lines = [f"model {self.name} (rule of {self.set}): "
                 + ("all requirements met" if self.met else f"{len(self.failures)} not met")]
        if self.metrics:
            lines.append("  ".join(f"{k}={v:.4g}" for k, v in self.metrics.items()))
        lines += [f"  - {f}" for f in self.failures]
        return "\n".join(lines)

    __str__ = table


def judge(bench: Benchmark, sim: Simulator, plant: Plant, ctrl, set: str,
          point=None) -> ModelVerdict:
    """Simulate ``ctrl`` on ``plant`` and judge the run by ``set``'s requirements."""
    name = sim.register(plant)
    return verdict_of(bench, sim, plant, sim.run(name, ctrl), set, point)


def judge_many(bench: Benchmark, sim: Simulator, plants: list, ctrl, set: str,
               points=None) -> list[ModelVerdict]:
    """:func:`judge` of several plants, simulated as batches of the compiled kernel.

    The same verdicts as one :func:`judge` each (the simulator's numbers do
    not depend on the batching).  Plants of one name go to separate batches;
    every plant registered here is dropped from ``sim`` afterwards.
    """
    points = [None] * len(plants) if points is None else list(points)
    groups: list[dict] = []
    for i, plant in enumerate(plants):       # a batch names each plant once
        g = next((g for g in groups if plant.name not in g), None)
        if g is None:
            groups.append(g := {})
        g[plant.name] = i
    out: list = [None] * len(plants)
    for g in groups:
        idx = list(g.values())
        for i in idx:
            sim.register(plants[i])
        runs = [Run(plants[i].name, ctrl) for i in idx]
        verdicts = sim.map_runs(runs, lambda r: verdict_of(
            bench, sim, sim.plant(r.run.model), r, set, points[g[r.run.model]]))
        for i, v in zip(idx, verdicts):
            out[i] = v
        for name in g:
            sim._plants.pop(name, None)
            sim._registered.discard(name)
    return out


def verdict_of(bench: Benchmark, sim: Simulator, plant: Plant, result, set: str,
               point=None) -> ModelVerdict:
    """Judge a finished run of ``plant`` by ``set``'s requirements."""
    band, limit = set_rule(bench, set)
    stab = stability_of(result, plant, bench)
    metrics, lc = None, math.inf
    if not result.diverged:
        metrics = compute_metrics(result.z, result.u, sim.sequence.holding, bench, band)
        lc = peak_to_peak(result.z, *bench.metrics.limit_cycle_window)
    fails = []
    if not stab.stable:
        fails.append(f"unstable: {stab.reason()}")
    elif metrics is not None:
        for e in bench.sequence.events:
            if e.settle and metrics[e.settle] >= limit:
                text = settle_text(e.settle, metrics[e.settle], (e.stop - e.start) * bench.h,
                                   limit)
                fails.append(f"settling: {text} (band {1e3 * band:g} mm)")
        if metrics["TNOISE"] >= bench.requirements.tnoise_max:
            fails.append(f"torque noise: TNOISE = {metrics['TNOISE']:.3f} Nm >= "
                         f"{bench.requirements.tnoise_max:g} Nm")
    factors = {f: 1.0 for f in FACTOR_FIELDS}
    factors.update(_factors_of(plant, bench))
    return ModelVerdict(plant.name, factors, set, metrics, stab, float(lc), fails,
                        None if point is None else np.asarray(point, dtype=float))


def _factors_of(plant: Plant, bench: Benchmark) -> dict[str, float]:
    p, q = plant.params, bench.plant
    out = {k: getattr(p, k) / getattr(q, k) for k in FACTOR_FIELDS if hasattr(q, k)}
    out["k1"] = plant.gear.k1_high / bench.gear.k1_high
    out["fa"] = p.fa1 / q.fa1
    return out


def evaluate_model(ctrl, factors: Mapping[str, float] | None = None, set: str | None = None,
                   bench: Benchmark | None = None, simulator: Simulator | None = None,
                   name: str | None = None) -> ModelVerdict:
    """Evaluate a controller on a model of your own parameters.

    Parameters
    ----------
    ctrl : DiscreteController or controller object
    factors : dict, optional
        Factors on the nominal (names of ``model_sets.csv``; missing ones 1).
    set : {"nom", "M1", "M2"}, optional
        Whose band and settling limit judge the run (default: the smallest
        of the M1 / M2 boxes that contains the model; module docstring).
    bench : Benchmark, optional
    simulator : Simulator, optional
    name : str, optional

    Returns
    -------
    ModelVerdict

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> v = evaluate_model(reference_pid(), {"Jm": 1.05, "k1": 0.9})
    >>> v.set, v.stability.stable, round(v.factors["k1"], 6)
    ('M1', True, 0.9)
    """
    bench = bench if bench is not None else (simulator.bench if simulator else load_benchmark())
    f = {k: 1.0 for k in FACTOR_FIELDS}
    if factors:
        unknown = [k for k in factors if k not in FACTOR_FIELDS]
        if unknown:
            raise UncertaintyError(f"unknown factor {unknown[0]!r}; factors are "
                                   f"{', '.join(FACTOR_FIELDS)}")
        bad = [k for k, v in factors.items() if not (math.isfinite(v) and v > 0)]
        if bad:
            raise UncertaintyError(f"factor {bad[0]} = {factors[bad[0]]} must be positive "
                                   "and finite")
        f.update({k: float(v) for k, v in factors.items()})
    set = set if set is not None else _default_set(bench, f)
    label = name or "model " + " ".join(f"{k}={v:g}" for k, v in f.items() if v != 1.0)
    plant = Plant.from_factors(bench, label if label != "model " else "nom*", f)
    return judge(bench, simulator or Simulator(bench, workers=1), plant, ctrl, set)


# -- the search over a box -------------------------------------------------------------

_SIMULATORS: dict = {}


class _PointJob:
    """Picklable task: judge ``ctrl`` at a list of normalized points of a box.

    ``threads`` simulate the points' runs in parallel in one process (the
    compiled kernel's threads; 1 on a worker of a process pool).
    """

    def __init__(self, box: UncertaintyBox, ctrl, set: str, threads: int = 1):
        self.params, self.bench, self.ctrl, self.set = box.parameters, box.bench, ctrl, set
        self.box_name, self.threads = box.name, threads

    def __call__(self, points) -> list[ModelVerdict]:
        key = (hash(self.bench), self.threads)
        if key not in _SIMULATORS:
            _SIMULATORS.clear()
            _SIMULATORS[key] = Simulator(self.bench, workers=self.threads)
        sim = _SIMULATORS[key]
        box = UncertaintyBox(self.params, self.bench, self.box_name)
        return judge_many(self.bench, sim, [box.plant(p) for p in points], self.ctrl,
                          self.set, points)


#: Searched quantities: metric names, then the limit-cycle amplitude.
def _quantities(bench: Benchmark) -> list[str]:
    return list(bench.metrics.order) + ["limit_cycle"]


@dataclass(frozen=True, eq=False)
class WorstPerformance:
    """Result of :func:`worst_case_performance`.

    Attributes
    ----------
    controller, box, set : str
    worst : dict
        Quantity (a metric name or ``"limit_cycle"``, m) -> ``(value, verdict)``
        at the worst model found among the stable runs.
    failures : list of ModelVerdict
        Every model found that violates a requirement (worst ratio first).
    worst_ratio : ModelVerdict
        The model of the largest requirement ratio.
    runs : int
    seconds : float
    limits : dict
        Quantity -> its requirement limit (settling, TNOISE, limit cycle).
    windows : dict
        Settling metric -> its event window's length (s): the value of a
        run that never settled (:func:`~robustdesign.evaluation.metrics.settling_time`).
    decay : float or None
        The limit-cycle rule's decay ratio (a late ring at least this times
        the earlier one is sustained).
    """

    controller: str
    box: str
    set: str
    worst: dict
    failures: list
    worst_ratio: ModelVerdict
    runs: int
    seconds: float
    limits: dict
    windows: dict = field(default_factory=dict)
    decay: float | None = None

    @property
    def met(self) -> bool:
        """No model found violates a requirement."""
        return not self.failures

    def table(self) -> str:
        """Worst value per quantity with its unit, limit and verdict, and where.

        Quantities without a limit have no verdict.  The limit cycle's rule
        is not its amplitude alone: a late ring of at least the limit that
        is also not decaying (BENCHMARK.md, "Requirements"); a larger ring
        that decays reads "decays".
        """
        from .metrics import unit

        bench_decay = self.decay
        lines = [f"nonlinear worst case of {self.controller!r} over box {self.box!r} "
                 f"(rule of {self.set}; {self.runs} runs, {self.seconds:.1f} s)",
                 f"{'quantity':<17} {'worst':>10} {'limit':>8} {'verdict':>8}  where"]
        for q, (v, who) in self.worst.items():
            lim = self.limits.get(q)
            if q == "limit_cycle":
                label, shown, ls = "limit_cycle [um]", f"{v * 1e6:10.4g}", f"{lim * 1e6:g}*"
                verdict = ("FAIL" if who.stability.limit_cycle_pp is not None
                           else "ok" if v < lim else "decays")
            else:
                label, shown = f"{q} [{unit(q)}]", f"{v:10.4g}"
                if q.startswith("Ts") and never_settled(v, self.windows.get(q)):
                    shown = f"{'never':>10}"
                ls = "" if lim is None else f"{lim:g}"
                verdict = "" if lim is None else ("ok" if v < lim else "FAIL")
            lines.append(f"{label:<17} {shown} {ls:>8} {verdict:>8}  {off_nominal(who.factors)}")
        if any(line.split()[2] == "never" for line in lines[2:]):
            lines.append("never: not settled within the event's window")
        lines.append("* limit cycle: a late ring of at least the limit peak-to-peak that is "
                     "not decaying" + (f" (at least {bench_decay:g} x the earlier window's ring)"
                                       if bench_decay else "") + "; a decaying ring is allowed")
        if self.failures:
            lines.append(f"{len(self.failures)} model(s) violate a requirement; worst: "
                         f"{self.failures[0].failures[0]}")
        return "\n".join(lines)

    __str__ = table

    def to_dict(self) -> dict:
        """JSON-ready summary."""
        def num(x):
            return None if not math.isfinite(x) else float(x)
        return {"runs": self.runs, "seconds": round(self.seconds, 3),
                "worst": {q: {"value": num(v), "limit": self.limits.get(q),
                              "parameters": {k: round(x, 6) for k, x in who.factors.items()}}
                          for q, (v, who) in self.worst.items()},
                "failures": [{"model": f.name, "failures": f.failures,
                              "parameters": {k: round(x, 6) for k, x in f.factors.items()}}
                             for f in self.failures]}


def _value(v: ModelVerdict, q: str) -> float:
    if q == "limit_cycle":
        return v.limit_cycle_pp
    return v.metrics[q]


def worst_case_performance(ctrl, box: UncertaintyBox, set: str | None = None,
                           samples: int = 32, seed: int = 0, method: str = "sobol",
                           points=(), starts: int = 2, iterations: int = 2, step: float = 0.5,
                           backend="serial", workers: int | None = None,
                           progress: Callable[[int, int], None] | None = None
                           ) -> WorstPerformance:
    """Search ``box`` for the worst nonlinear performance of ``ctrl`` (module docstring).

    Parameters
    ----------
    ctrl : DiscreteController or controller object
    box : UncertaintyBox
    set : str, optional
        Whose band and settling limit apply (default: the box's name, which
        must then be ``"M1"`` or ``"M2"``).
    samples, seed, method
        The space-filling start (:meth:`UncertaintyBox.sample`).
    points : array_like
        Extra normalized points to evaluate first (e.g. the linear worst cases).
    starts, iterations, step
        Compass search: from the ``starts`` worst models by requirement
        ratio, ``iterations`` rounds of the ``2 n`` points ``+-step`` along
        each coordinate (clipped to the box), moving to the worst, halving
        the step when none is worse.
    backend : {"serial", "local", "dask"} or Backend
    workers : int, optional
    progress : callable, optional
        ``progress(done, total)`` after each batch (total is an estimate).

    Returns
    -------
    WorstPerformance

    Examples
    --------
    >>> from robustdesign import reference_pid
    >>> box = UncertaintyBox.from_ranges({"k1": 0.1}, name="M1")
    >>> wp = worst_case_performance(reference_pid(), box, samples=2, starts=1, iterations=1)
    >>> wp.runs, wp.set, "Ts1" in wp.worst       # nominal, 2 samples, 2 compass steps
    (5, 'M1', True)
    """
    from ..parallel import get_backend

    t0 = time.perf_counter()
    set = set if set is not None else box.name
    set_rule(box.bench, set)
    own = not hasattr(backend, "map")
    be = get_backend(backend, workers)
    job = _PointJob(box, ctrl, set, _threads(be))
    pts = [np.zeros(box.dim)] + [np.asarray(p, dtype=float) for p in points]
    pts += list(box.sample(samples, seed, method)) if samples else []
    total = len(pts) + starts * iterations * 2 * box.dim
    verdicts: list[ModelVerdict] = []
    try:
        verdicts += be.map_batches(job, pts)
        if progress:
            progress(len(verdicts), total)
        ratios = [v.ratio(box.bench) for v in verdicts]
        order = np.argsort(-np.array(ratios), kind="stable")[:starts]
        base = len(verdicts)
        for found in _compass(be, job, box, [verdicts[i] for i in order], iterations, step,
                              lambda n: progress(base + n, total) if progress else None):
            verdicts += found
    finally:
        if own:
            be.close()
    return _summarize(ctrl, box, set, verdicts, time.perf_counter() - t0)


def _threads(backend) -> int:
    """Kernel threads of one job: the cores when the backend runs in this process."""
    import os

    return (os.cpu_count() or 1) if backend.kind == "serial" else 1


def _compass(be, job, box, starts: list, iterations, step, tick) -> list[list]:
    """Compass searches maximizing the requirement ratio, one from each of ``starts``.

    The searches advance together (one batch of trial points per round); each
    moves on its own results only.  Returns the verdicts of each search.
    """
    bench = box.bench
    out = [[] for _ in starts]
    best, s = list(starts), [step] * len(starts)
    for _ in range(iterations):
        trial = []
        for b, sk in zip(best, s):
            for j in range(box.dim):
                for sign in (1.0, -1.0):
                    p = b.point.copy()
                    p[j] = np.clip(p[j] + sign * sk, -1.0, 1.0)
                    trial.append(p)
        res = be.map_batches(job, trial)
        n = 2 * box.dim
        for k in range(len(starts)):
            mine = res[k * n:(k + 1) * n]
            out[k] += mine
            top = max(mine, key=lambda v: v.ratio(bench))
            if top.ratio(bench) > best[k].ratio(bench):
                best[k] = top
            else:
                s[k] /= 2
        tick(sum(len(o) for o in out))
    return out


def _summarize(ctrl, box, set, verdicts, seconds) -> WorstPerformance:
    bench = box.bench
    _, limit = set_rule(bench, set)
    limits = {e.settle: limit for e in bench.sequence.events if e.settle}
    limits["TNOISE"] = bench.requirements.tnoise_max
    limits["limit_cycle"] = bench.metrics.limit_cycle_max
    windows = {e.settle: (e.stop - e.start) * bench.h for e in bench.sequence.events
               if e.settle}
    finite = [v for v in verdicts if v.metrics is not None]
    worst = {}
    for q in _quantities(bench):
        if finite:
            v = max(finite, key=lambda m: _value(m, q))
            worst[q] = (_value(v, q), v)
    failures = sorted((v for v in verdicts if not v.met), key=lambda v: -v.ratio(bench))
    top = max(verdicts, key=lambda v: v.ratio(bench))
    return WorstPerformance(getattr(ctrl, "name", type(ctrl).__name__), box.name, set, worst,
                            failures, top, len(verdicts), seconds, limits, windows,
                            bench.metrics.limit_cycle_decay)
